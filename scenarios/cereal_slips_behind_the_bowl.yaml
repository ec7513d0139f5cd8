name: The cereal slips behind the bowl
description: >
  Experiment 2's crowded table (crowded_set_aside.yaml), with the cereal
  box slipping from the hand as it pours (a case of bench/disturb.py). It
  stands behind the bowl, which blocks every grasp of it: the repair sets
  the bowl aside. The left hand, whose side of the table was all in the
  box's approach, set it down in front of the box again at every repair,
  and the robot gave up. A carry now takes a spot out of every object's
  approach where any hand or base pose has one, and the check of a
  set-aside's next step sees the world with the blocker in the hand.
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
  - after: {started: cereal box pour bowl}
    delay: 1.909
    disturbance: {drop: cereal box}
expect:
  end:
    - contains(bowl, cereal box)
    - contains(bowl, milk carton)
    - hands empty
    - nothing on the floor
  run:
    repaired: true
    order: [cereal box move bowl, bowl grasp bowl, bowl release bowl, cereal box grasp cereal box,
            cereal box pour bowl, milk carton pour bowl]
time_limit: 150
