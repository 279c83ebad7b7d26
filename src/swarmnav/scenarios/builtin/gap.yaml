name: gap
description: Two obstacles with a 20 m gap between them straight on the way; the queue flies through it.
seed: 1
arena: {width: 700, height: 500}
duration: 300
destination: [650, 250]
swarm:
  count: 5
  spawn: {region: [[20, 180], [140, 320]], min_separation: 8}
obstacles:
  - {rectangle: {center: [350, 200], size: [16, 80]}}
  - {rectangle: {center: [350, 300], size: [16, 80]}}
