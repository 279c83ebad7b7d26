name: ring-corridor
description: Eight drones in a ring, 12 m apart, enter a 25 m wide corridor 150 m long; the ring shrinks to pass and grows again.
seed: 1
arena: {width: 700, height: 500}
duration: 300
destination: [650, 250]
swarm:
  count: 8
  spawn: {region: [[20, 190], [100, 310]], min_separation: 8}
formation: {shape: ring, spacing: 12}
obstacles:
  - {rectangle: {center: [375, 118.75], size: [150, 237.5]}}
  - {rectangle: {center: [375, 381.25], size: [150, 237.5]}}
