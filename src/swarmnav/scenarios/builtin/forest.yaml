name: forest
description: A seeded random field of 40 round obstacles between spawn and destination.
seed: 1
arena: {width: 700, height: 500}
duration: 600
destination: [650, 250]
swarm:
  count: 5
  spawn: {region: [[20, 170], [140, 330]], min_separation: 8}
obstacle_field: {count: 40, radius: [3, 8], clearance: 30, region: [[180, 20], [600, 480]]}
