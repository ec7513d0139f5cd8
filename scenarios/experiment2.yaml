name: Experiment 2 (paper Fig. 10 a-b)
description: >
  "Make me a cereal" while the pepper stands in front of the milk carton: the
  internal simulator finds the grasp obstructed and repair sets the pepper
  aside first.  Later the user arranges the cereal box onto the tray; the
  robot infers the intention and arranges the milk carton onto the tray too.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: tray, category: place, on: table, position: [0.55, 0.4, 0.75]}
    - {name: blue bottle, category: container, on: table, position: [0.64, -0.02, 0.8]}
    - {name: pepper, category: shaker, on: table, position: [0.45, -0.12, 0.78]}
    - {name: milk carton, category: milk, on: table, position: [0.6, -0.14, 0.82]}
    - {name: bowl, category: bowl, on: table, position: [0.5, 0.1, 0.76]}
    - {name: cereal box, category: cereal, on: table, position: [0.58, -0.34, 0.85]}
timeline:
  - {at: 0.5, command: Make me a cereal}
  - at: 110
    user: [cereal box grasp cereal box, cereal box move tray, cereal box locate tray, cereal box release cereal box]
expect:
  end:
    - contains(bowl, cereal box)
    - contains(bowl, milk carton)
    - on(cereal box, tray)
    - on(milk carton, tray)
    - hands empty
    - nothing on the floor
  run:
    repaired: true
    paused: true
    order:
      - cereal box pour bowl
      - pepper grasp pepper
      - pepper release pepper
      - milk carton grasp milk carton
      - milk carton pour bowl
      - milk carton move tray
      - milk carton locate tray
      - milk carton release milk carton
    user: [cereal box grasp cereal box, cereal box move tray, cereal box locate tray, cereal box release cereal box]
time_limit: 220
