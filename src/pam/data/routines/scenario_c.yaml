# Scenario C: a study session with a snack break, written so that the same perceived
# moment calls for different help in two phases. Opening the notebook the first time
# asks for the pencil case; opening it again after the break means the snack can go.
# Closing it the first time starts the break (the crackers); closing it at the end
# means the pencil case can go. A memory that knows the phases can tell these apart;
# a flat list of cues cannot, from the words alone.
format: pam.routine/v1
name: scenario_c
description: A study session with a snack break; the same cue means different help per phase.
catalog:
  name: scenario_c
  tasks:
    - id: T1
      action: Pick up the pencil case and place it next to the person.
      aliases: [pencil box, pen case]
    - id: T2
      action: Pick up the crackers and place it next to the person.
      aliases: [cracker box, box of crackers]
    - id: T3
      action: Pick up the juice and place it next to the person.
      aliases: [juice bottle, bottle of juice]
    - id: T4
      action: Pick up the crackers and place it in the designated storage area.
      aliases: [cracker box, box of crackers]
    - id: T5
      action: Pick up the juice and place it in the designated storage area.
      aliases: [juice bottle, bottle of juice]
    - id: T6
      action: Pick up the pencil case and place it in the designated storage area.
      aliases: [pencil box, pen case]
tick_hz: 10
jitter: 0.05
robot: {reach_s: 2.0, carry_s: 3.0}

objects:
  - {name: pencil_case, start: storage, shape: box, size: [0.10, 0.04, 0.025], color: [0.20, 0.35, 0.85],
     at: [-0.30, 0.20], aliases: [pencil case, pencil box, pen case]}
  - {name: crackers, start: storage, shape: box, size: [0.07, 0.10, 0.03], color: [0.90, 0.70, 0.25],
     at: [0.30, 0.20], aliases: [cracker box, box of crackers]}
  - {name: juice, start: storage, shape: cylinder, size: [0.03, 0.09], color: [0.98, 0.55, 0.10],
     at: [0.45, 0.22], aliases: [juice bottle, bottle of juice]}
  - {name: notebook, start: near_person, shape: box, size: [0.10, 0.14, 0.008], color: [0.55, 0.25, 0.70],
     state: closed, at: [0.05, 0.05]}
  - {name: mug, start: gone, shape: cylinder, size: [0.04, 0.05], color: [0.15, 0.70, 0.30],
     at: [-0.55, -0.05]}
  - {name: phone, start: gone, shape: box, size: [0.035, 0.07, 0.005], color: [0.05, 0.05, 0.05],
     at: [0.55, -0.10]}

phases:
  - name: arrival
    steps:
      - {id: enter, do: enter, duration: 4}
      - {id: sit_down, do: sit_down, duration: 3}
      - {id: settle, do: idle, duration: 6, activity: sitting still}
  - name: studying
    steps:
      - {id: open_notebook, do: open, object: notebook, duration: 3}
      - {id: read_first, do: idle, duration: 7, activity: reading the notebook}
      - {id: fetch_pencil_case, do: fetch_from_storage, object: pencil_case, duration: 6}
      - {id: write_first, do: use, object: pencil_case, duration: 30}
  - name: break
    steps:
      - {id: close_notebook, do: close, object: notebook, duration: 3}
      - {id: stretch, do: idle, duration: 7, activity: stretching}
      - {id: fetch_crackers, do: fetch_from_storage, object: crackers, duration: 6}
      - {id: eat_first, do: eat, object: crackers, duration: 12}
      - {id: fetch_juice, do: fetch_from_storage, object: juice, duration: 6}
      - {id: drink_juice, do: drink, object: juice, duration: 6}
      - {id: eat_more, do: eat, object: crackers, duration: 10}
      - {id: rest, do: idle, duration: 6, activity: resting}
      - {id: put_back_juice, do: put_back, object: juice, duration: 5}
  - name: studying_again
    steps:
      - {id: reopen_notebook, do: open, object: notebook, duration: 3}
      - {id: write_second, do: use, object: pencil_case, duration: 18}
      - {id: put_back_crackers, do: put_back, object: crackers, duration: 5}
      - {id: write_last, do: use, object: pencil_case, duration: 30}
  - name: wrap_up
    steps:
      - {id: close_notebook_end, do: close, object: notebook, duration: 3}
      - {id: gather, do: idle, duration: 6, activity: gathering things}
      - {id: put_back_pencil_case, do: put_back, object: pencil_case, duration: 5}
      - {id: stand_up, do: stand_up, duration: 3}
      - {id: leave, do: leave, duration: 4}

annotations:
  T1: {from: {kind: open, object: notebook}, occurrence: 1, note: "studying starts: something to write with"}
  T2: {from: {kind: close, object: notebook}, occurrence: 1, note: "the break starts: the snack"}
  T3: {from: {kind: eat, object: crackers, at: start}, once: true, note: "crackers make one thirsty"}
  T4: {from: {kind: open, object: notebook}, occurrence: 2, note: "back to work: the snack can go"}
  T5: {from: {kind: drink, object: juice}, note: "done drinking"}
  T6: {from: {kind: close, object: notebook}, occurrence: 2, note: "done for the day: the pencil case can go"}

variants:
  day1:
    description: A calm first day.
  day2:
    description: A longer break; a mug on the desk.
    durations: {settle: 8, read_first: 9, stretch: 9, rest: 9, write_second: 22}
    desk: {mug: desk}
  day3:
    description: A quick start and a long second stretch; a phone on the desk.
    timing_scale: 0.9
    durations: {read_first: 5, write_first: 25, write_second: 26, write_last: 35}
    desk: {phone: desk}
  day4:
    description: A short break.
    durations: {stretch: 5, eat_first: 9, eat_more: 7, rest: 4, write_second: 14}
  day5:
    description: The fastest day; mug and phone on the desk.
    timing_scale: 0.85
    durations: {settle: 5, read_first: 5, stretch: 5, write_second: 15}
    desk: {mug: desk, phone: desk}
  juice_first:
    description: >-
      Routine change: the person now fetches the juice before the crackers, so the juice
      is the first need of the break.
    routine_change: true
    move:
      - {step: fetch_juice, after: stretch}
      - {step: drink_juice, after: fetch_juice}
    insert:
      - {before: fetch_crackers, step: {id: sip_pause, do: idle, duration: 6, activity: resting}}
    annotations:
      T3: {from: {kind: close, object: notebook}, occurrence: 1, note: "the juice comes first now"}
      T2: {from: {kind: drink, object: juice}, once: true, note: "the crackers follow the juice"}

days: [day1, day2, day3, day4, day5]
