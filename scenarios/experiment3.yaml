name: Experiment 3 (paper Fig. 10 c-d)
description: >
  Two tables (the word `table` in plans is the one the robot stands at).
  The user places a cup in front of the robot and says nothing; the robot infers a drink request, drives to the side table,
  sets aside the pepper that hides the blue bottle, brings the bottle,
  pours into the cup and puts the bottle back where it was.
world:
  tables: [dining table, side table]
  robot: {at: dining table}
  objects:
    - {name: cup, category: container, on: dining table, position: [0.56, 0.42, 0.78]}
    - {name: bowl, category: bowl, on: dining table, position: [0.6, -0.3, 0.76]}
    - {name: pepper, category: shaker, on: side table, position: [0.45, 0.05, 0.78]}
    - {name: blue bottle, category: container, on: side table, position: [0.6, 0.06, 0.82]}
timeline:
  - at: 1.0
    user: [cup grasp cup, cup move table, cup locate table, cup release cup]
expect:
  end:
    - contains(cup, blue bottle)
    - on(cup, dining table)
    - on(blue bottle, side table)
    - hands empty
    - nothing on the floor
  run:
    paused: true
    repaired: true
    order:
      - side table go side table
      - pepper grasp pepper
      - pepper release pepper
      - blue bottle grasp blue bottle
      - dining table go dining table
      - blue bottle pour cup
      - side table go side table
      - blue bottle locate blue bottle
      - blue bottle release blue bottle
    user: [cup grasp cup, cup move table, cup locate table, cup release cup]
time_limit: 200
