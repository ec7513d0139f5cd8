# Both hands are full (cereal box in the left, pepper in the right) when the
# plan asks for the milk: repair puts one of them down first.
behaviour: milk grasp milk
tables: [table]
robot: {at: table}
objects:
  - {name: cereal box, category: cereal, hand: left, origin: table}
  - {name: pepper, category: shaker, hand: right, origin: table}
  - {name: milk, category: milk, on: table, position: [0.55, -0.15, 0.80]}
  - {name: green bowl, category: bowl, on: table, position: [0.50, 0.05, 0.76], contains: [cereal box]}
