name: A bottle appears in the way
description: >
  Someone puts a bottle down right in front of the coke just after the
  command, while the robot's head looks at the coke from where it already
  saw everything. The internal simulator's check plans in the scene, so it
  finds the grasp blocked by the bottle, which the robot has not seen yet:
  no repair planned from what it has seen can set the bottle aside. The
  robot looks over the table first (a look, not a repair), then the repair
  sets the bottle aside and the coke is poured. Before, three repairs of a
  world without the bottle came to nothing and the robot gave up.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: coke, category: drink, on: table, position: [0.6, -0.25, 0.8]}
    - {name: red cup, category: container, on: table, position: [0.5, 0.1, 0.78]}
timeline:
  - {at: 0.5, command: a coke please}
  - {at: 1.0, disturbance: {add: blue bottle, category: container, to: [0.48, -0.22]}}
expect:
  end:
    - contains(red cup, coke)
    - on(blue bottle, table)
    - hands empty
    - nothing on the floor
  run:
    repaired: true
    order: [blue bottle grasp blue bottle, blue bottle release blue bottle, coke grasp coke, coke pour red cup]
time_limit: 150
