name: The ketchup slips on a full table
description: >
  The three things onto one tray (tray_of_three.yaml), with the ketchup
  slipping from the hand as it is grasped (a case of bench/disturb.py).
  On a table of ten objects, the repairs that follow set the pepper, the
  cup, the bowl and the soda aside, and no free spot is out of every
  object's approach. The repair held the bowl while the other hand set the
  soda down where the bowl had stood, and no spot was left for the bowl;
  the pepper went behind the tray, and the salt set on the tray in front of
  it was taken back off. A repair now finishes one object's part before the
  other hand grasps where that order is valid too, a set-aside may stand in
  front of an object the robot no longer goes to where none is out of
  every approach, and nothing is set aside behind a tray.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: tray, category: place, on: table, position: [0.55, 0.3, 0.75]}
    - {name: ketchup, category: squeezer, on: table, position: [0.5, -0.1, 0.8]}
    - {name: pepper, category: shaker, on: table, position: [0.45, -0.24, 0.78]}
    - {name: salt, category: shaker, on: table, position: [0.6, -0.3, 0.78]}
    - {name: soda, category: drink, on: table, position: [0.64, 0.0, 0.8]}
    - {name: bowl, category: bowl, on: table, position: [0.48, 0.02, 0.76]}
    - {name: cup, category: container, on: table, position: [0.62, -0.15, 0.78]}
    - {name: sugar, category: shaker, on: table, position: [0.45, -0.38, 0.78]}
    - {name: mayonnaise, category: squeezer, on: table, position: [0.62, -0.45, 0.8]}
    - {name: water, category: drink, on: table, position: [0.75, -0.3, 0.8]}
timeline:
  - {at: 0.5, command: "Put the ketchup, the pepper and the salt on the tray"}
  - after: {started: ketchup grasp ketchup}
    delay: 4.29272
    disturbance: {drop: ketchup}
expect:
  end:
    - on(ketchup, tray)
    - on(salt, tray)
    - on(pepper, tray)
    - hands empty
    - nothing on the floor
  run:
    repaired: true
time_limit: 240
