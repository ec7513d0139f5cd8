name: carton behind a bottle
description: >
  The chocolate milk stands far out, a bottle to the left of its straight approach.
  A carton cannot be gripped with the hand turned off its faces (the fingers would
  slide into its corners), so the bottle is set aside and the carton taken square on.
world:
  tables: [table]
  robot: {at: table}
  objects:
  - {name: blue bottle, category: container, 'on': table, position: [0.468, 0.171, 0.82]}
  - {name: tray, category: place, 'on': table, position: [0.57, -0.295, 0.73]}
  - {name: chocolate milk, category: milk, 'on': table, position: [0.616, 0.06, 0.82]}
timeline:
- {at: 0.5, command: Put the chocolate milk on the tray}
expect:
  end:
  - on(chocolate milk, tray)
  - hands empty
  - nothing on the floor
time_limit: 120.0
