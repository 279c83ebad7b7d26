name: queue-20
description: Twenty drones forming one queue and keeping it through a sparse field of round obstacles.
seed: 1
arena: {width: 1200, height: 600}
duration: 700
destination: [1150, 300]
swarm:
  count: 20
  spawn: {region: [[20, 120], [220, 480]], min_separation: 8}
formation: {shape: queue, spacing: 12, tolerance: 1.5}
obstacle_field: {count: 24, radius: [3, 8], clearance: 30, region: [[350, 30], [1050, 570]]}
