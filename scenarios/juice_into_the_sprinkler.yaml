name: Juice into the only container, a sprinkler
description: >
  The contract counts every sprinkler as a container, and a drink goes into
  the first container listed: here the only one is a sprinkler, declared as
  a sprinkler. The memory plans the pour into it; the robot's world now
  lets a sprinkler receive a pour too (before, the check refused it: "not a
  bowl, cup, pot, plate or container", and the robot set the juice down and
  stopped).
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: orange juice, category: drink, on: table, position: [0.55, -0.3, 0.8]}
    - {name: green sprinkler, category: sprinkler, on: table, position: [0.5, 0.05, 0.8]}
timeline:
  - {at: 0.5, command: Can you give me orange juice}
expect:
  end:
    - contains(green sprinkler, orange juice)
    - on(orange juice, table)
    - hands empty
    - nothing on the floor
  run:
    order: [orange juice grasp orange juice, orange juice pour green sprinkler, orange juice release orange juice]
time_limit: 90
