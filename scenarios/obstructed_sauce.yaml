name: Soy sauce behind the ketchup
description: The ketchup in front of the soy sauce is set aside by repair before the pour.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: ketchup, category: squeezer, on: table, position: [0.45, -0.2, 0.8]}
    - {name: soy sauce, category: sauce, on: table, position: [0.6, -0.2, 0.8]}
    - {name: blue cup, category: container, on: table, position: [0.5, 0.25, 0.78]}
timeline:
  - {at: 0.5, command: I want some soy sauce}
expect:
  end:
    - contains(blue cup, soy sauce)
    - hands empty
    - nothing on the floor
  run:
    repaired: true
    order: [ketchup grasp ketchup, ketchup release ketchup, soy sauce grasp soy sauce, soy sauce pour blue cup]
time_limit: 120
