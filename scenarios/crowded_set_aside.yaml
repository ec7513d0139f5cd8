name: Crowded set-aside
description: >
  Experiment 2's table with every object moved by up to 3 cm (layout 3 of
  bt_exec/layouts.py).  The pepper stands in front of the milk carton, and
  the first spot beside it where the robot would set the pepper aside is one
  the right arm cannot reach down to past the bowl.  The geometric check
  rules that spot out and tries others, and the execution sets the pepper
  down where the check found room.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: tray, category: place, on: table, position: [0.5371, 0.4195, 0.75]}
    - {name: blue bottle, category: container, on: table, position: [0.6528, -0.0328, 0.8]}
    - {name: pepper, category: shaker, on: table, position: [0.4725, -0.1132, 0.78]}
    - {name: milk carton, category: milk, on: table, position: [0.5926, -0.139, 0.82]}
    - {name: bowl, category: bowl, on: table, position: [0.4985, 0.1043, 0.76]}
    - {name: cereal box, category: cereal, on: table, position: [0.569, -0.3535, 0.85]}
timeline:
  - {at: 0.5, command: Make me a cereal}
expect:
  end:
    - contains(bowl, cereal box)
    - contains(bowl, milk carton)
    - hands empty
    - nothing on the floor
  run:
    repaired: true
    order: [cereal box pour bowl, pepper grasp pepper, pepper release pepper, milk carton pour bowl]
time_limit: 120
