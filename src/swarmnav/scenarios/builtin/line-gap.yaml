name: line-gap
description: Seven drones abreast, 12 m apart, before a 20 m opening in a wall across the arena; the line folds into a column to pass and opens out again.
seed: 1
arena: {width: 700, height: 500}
duration: 300
destination: [650, 250]
swarm:
  count: 7
  spawn: {region: [[20, 190], [100, 310]], min_separation: 8}
formation: {shape: line, spacing: 12}
obstacles:
  - {rectangle: {center: [350, 120], size: [10, 240]}}
  - {rectangle: {center: [350, 380], size: [10, 240]}}
