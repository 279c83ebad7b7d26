name: wedge-forest
description: Seven drones in a V (90°, 12 m along each arm) through a seeded random forest of 40 round obstacles.
seed: 1
arena: {width: 700, height: 500}
duration: 600
destination: [650, 250]
swarm:
  count: 7
  spawn: {region: [[20, 190], [100, 310]], min_separation: 8}
formation: {shape: wedge, spacing: 12, angle: 90}
obstacle_field: {count: 40, radius: [3, 8], clearance: 30, region: [[180, 20], [600, 480]]}
