name: Corn flakes and oat milk
description: >
  The world names its cereal and milk in words the catalogue does not list
  ("corn flakes", "oat milk") and declares their categories. The memory,
  which reads names only, is asked with catalogue names of those
  categories in their place (core/aliases.py), and the plan comes back in
  the world's names: both parts, not the milk's alone.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: corn flakes, category: cereal, on: table, position: [0.6, -0.38, 0.85]}
    - {name: oat milk, category: milk, on: table, position: [0.5, -0.22, 0.82]}
    - {name: salt, category: shaker, on: table, position: [0.46, -0.05, 0.78]}
    - {name: blue bowl, category: bowl, on: table, position: [0.55, 0.2, 0.76]}
    - {name: lemonade, category: drink, on: table, position: [0.62, 0.42, 0.8]}
timeline:
  - {at: 0.5, command: make me a bowl of corn flakes please}
expect:
  end:
    - contains(blue bowl, corn flakes)
    - contains(blue bowl, oat milk)
    - not contains(blue bowl, lemonade)
    - hands empty
    - nothing on the floor
  run:
    order: [corn flakes grasp corn flakes, corn flakes pour blue bowl, oat milk grasp oat milk, oat milk pour blue bowl]
    absent: [lemonade grasp lemonade]
time_limit: 150
