name: The user starts the toast, the robot finishes it
description: >
  The user puts a bagel into the toaster and stops; the robot infers the
  rest of the toast (push the button, wait, take the bagel out onto the
  plate). The simulated user could not put anything into anything: it
  stood holding the bagel, and the robot watched it until the time limit.
  Its put is now read as the language says it ("bagel locate toaster,
  bagel put toaster"), which the memory continues.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: toaster, category: toaster, on: table, position: [0.62, -0.25, 0.8]}
    - {name: bagel, category: bread, on: table, position: [0.5, 0.1, 0.79]}
    - {name: blue plate, category: plate, on: table, position: [0.52, 0.35, 0.758]}
timeline:
  - at: 1.0
    user: [bagel grasp bagel, bagel put toaster]
expect:
  end:
    - on(bagel, blue plate)
    - hands empty
    - nothing on the floor
  run:
    paused: true
    user: [bagel grasp bagel, bagel locate toaster, bagel put toaster]
    order: [button push button, toaster wait toaster, bagel grasp bagel, bagel locate blue plate, bagel release bagel]
time_limit: 120
