name: open
description: Five drones form a queue and cross an empty arena.
seed: 1
arena: {width: 700, height: 500}
dt: 0.05
duration: 300
destination: [650, 250]
arrival_radius: 15
swarm:
  count: 5
  spawn: {region: [[20, 50], [180, 450]], min_separation: 8}
formation: {shape: queue, spacing: 12, tolerance: 1.5}
