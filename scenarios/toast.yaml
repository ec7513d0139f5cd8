name: Toasting a bagel
description: The bread the command names goes into the toaster, the button is pushed, and it ends on the plate.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: white bread, category: bread, on: table, position: [0.45, 0.4, 0.8]}
    - {name: bagel, category: bread, on: table, position: [0.45, -0.25, 0.8]}
    - {name: toaster, category: toaster, on: table, position: [0.55, 0.05, 0.8]}
    - {name: white plate, category: plate, on: table, position: [0.5, -0.45, 0.75]}
timeline:
  - {at: 0.5, command: "could you toast the bagel ?"}
expect:
  end:
    - toasted(bagel)
    - on(bagel, white plate)
    - on(white bread, table)
    - hands empty
    - nothing on the floor
  run:
    order: [bagel grasp bagel, bagel put toaster, button push button, toaster wait toaster, bagel locate white plate,
            bagel release bagel]
time_limit: 120
