name: queue-10
description: Ten drones forming one queue and keeping it through a sparse field of round obstacles.
seed: 1
arena: {width: 1000, height: 500}
duration: 600
destination: [950, 250]
swarm:
  count: 10
  spawn: {region: [[20, 120], [170, 380]], min_separation: 8}
formation: {shape: queue, spacing: 12, tolerance: 1.5}
obstacle_field: {count: 20, radius: [3, 8], clearance: 30, region: [[300, 30], [850, 470]]}
