name: Back from the plate
description: >
  Toast the french bread and set it on the plate (random layout toast 43).
  The left arm's way back from the plate after letting the toast go: OMPL's
  shortcuts pulled its path taut round the plate, to the arms' clearance
  exactly, and the planning scene's sweep check found one step a hair too
  near; the same path came back from the second, finer try, and the robot
  carried the toast back to the table. Its path unshortened, shortened again
  by the sweep check itself, takes the arm back.
world:
  tables: [table]
  robot: {at: table}
  objects:
  - {name: green plate, category: plate, 'on': table, position: [0.557, -0.068, 0.728]}
  - {name: bagel, category: bread, 'on': table, position: [0.548, 0.403, 0.76]}
  - {name: french bread, category: bread, 'on': table, position: [0.458, -0.414, 0.76]}
  - {name: toaster, category: toaster, 'on': table, position: [0.537, 0.228, 0.8]}
  - {name: donut, category: bread, 'on': table, position: [0.591, -0.299, 0.76]}
timeline:
- {at: 0.5, command: toast the french bread}
expect:
  end:
  - toasted(french bread)
  - on(french bread, green plate)
  - not toasted(bagel)
  - on(bagel, table)
  - not toasted(donut)
  - on(donut, table)
  - hands empty
  - nothing on the floor
  run:
    repaired: false
    order: [french bread locate green plate, french bread release french bread]
time_limit: 150.0
