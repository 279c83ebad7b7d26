name: hexagon-forest
description: A regular hexagon of seven drones (six round one, 12 m apart) through a seeded random forest, as Swarm-Formation's demonstration.
seed: 1
arena: {width: 700, height: 500}
duration: 600
destination: [650, 250]
swarm:
  count: 7
  spawn: {region: [[20, 190], [100, 310]], min_separation: 8}
formation: {shape: hexagon, spacing: 12}
obstacle_field: {count: 40, radius: [3, 8], clearance: 30, region: [[180, 20], [600, 480]]}
