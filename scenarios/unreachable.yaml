name: Out of reach
description: >
  The soda stands at the far edge of the table, beyond both arms: the
  geometric check says unreachable, repair has nothing to offer, and the
  robot stops with its hands empty.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: soda, category: drink, on: table, position: [0.98, 0.0, 0.8]}
    - {name: yellow cup, category: container, on: table, position: [0.5, 0.2, 0.78]}
timeline:
  - {at: 0.5, command: give me soda}
expect:
  end:
    - hands empty
    - nothing on the floor
    - on(soda, table)
  run:
    stopped: true
    absent: [soda pour yellow cup]
time_limit: 60
