name: Toy box moved beyond the hand
description: >
  The left hand has just taken a toy when the user moves the toy box to
  the table's far right corner, beyond the left arm from every base pose.
  The throw fails; repair sets the toy down and grasps it again, and the
  grasp's check takes the right hand, the one that can then throw it (the
  base drives 0.2 m left for the grasp, then toward the table for the
  throw).  Before, the robot stopped with the toy in its hand.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: red arc toy, category: toy, on: table, position: [0.5, 0.35, 0.745]}
    - {name: toy box a, category: toy box, on: table, position: [0.6, 0.1, 0.78]}
timeline:
  - {at: 0.5, command: sort those toys out}
  - after: {finished: red arc toy grasp red arc toy}
    delay: 0.2
    disturbance: {move: toy box a, to: [0.8, -0.5]}
expect:
  end:
    - in(red arc toy, toy box a)
    - hands empty
    - nothing on the floor
  run:
    repaired: true
    order: [red arc toy grasp red arc toy, red arc toy release red arc toy, red arc toy grasp red arc toy,
            red arc toy throw toy box a]
time_limit: 60
