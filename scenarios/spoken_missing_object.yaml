name: The milk is taken away mid-task, the command spoken
description: >
  missing_object.yaml with its command spoken: "make me a cereal" in a WAV
  file (espeak-ng, 16 kHz mono), heard by the recognizer as the event fires.
  Someone takes the milk carton away while the robot does the cereal part:
  the milk part is not executable and cannot be repaired ("no executable
  behaviour"), so the robot goes back to its initial state with nothing in
  hand.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: bowl, category: bowl, on: table, position: [0.5, 0.0, 0.76]}
    - {name: cereal box, category: cereal, on: table, position: [0.58, -0.3, 0.85]}
    - {name: milk carton, category: milk, on: table, position: [0.55, 0.3, 0.82]}
timeline:
  - {at: 0.5, command: {audio: audio/make_me_a_cereal.wav}}
  - {at: 4.0, disturbance: {remove: milk carton}}
expect:
  end:
    - contains(bowl, cereal box)
    - hands empty
    - nothing on the floor
  run:
    stopped: true
    absent: [milk carton grasp milk carton]
time_limit: 120
