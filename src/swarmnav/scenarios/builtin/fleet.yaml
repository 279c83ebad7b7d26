name: fleet
description: Many squads of five cross a wide arena through a random obstacle field; size it with --set swarm.count=N --set obstacle_field.count=M --set arena.width=W --set arena.height=H.
seed: 1
arena: {width: 1000, height: 1000}
duration: 300
destinations: {}
arrival_radius: 15
swarm:
  count: 100
  squad_size: 5
  spawn: {min_separation: 8}
obstacle_field: {count: 50, radius: [2, 8], clearance: 30}
record_every: 20
