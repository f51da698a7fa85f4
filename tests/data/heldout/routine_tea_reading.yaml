# Held-out routine: an afternoon tea-and-reading break at the desk.
# The person comes in with a teacup and a tea bag, fetches the kettle and pours, steeps the
# tea bag and throws it away, reads a book with the tea, has biscuits from a tin halfway
# through, then pushes the empty cup aside, puts it away and leaves. The teacup is used in
# every phase; the kettle and the biscuit tin are fetched and put back; the tea bag ends in
# the trash. Written independently of the system under test (see README.md).
format: pam.routine/v1
name: tea_reading
description: Afternoon tea break with a book and biscuits (held-out routine).
catalog:
  name: tea_reading
  tasks:
    - id: T1
      action: Pick up the kettle and place it next to the person.
      aliases: [electric kettle, tea kettle]
    - id: T2
      action: Pick up the kettle and place it in the designated storage area.
      aliases: [electric kettle, tea kettle]
    - id: T3
      action: Pick up the used tea bag and place it in the trash can.
      aliases: [tea bag, teabag]
    - id: T4
      action: Pick up the biscuit tin and place it next to the person.
      aliases: [tin of biscuits, cookie tin, biscuits]
    - id: T5
      action: Pick up the biscuit tin and place it in the designated storage area.
      aliases: [tin of biscuits, cookie tin, biscuits]
    - id: T6
      action: Pick up the teacup and place it in the designated storage area.
      aliases: [tea cup, empty teacup, cup]
tick_hz: 10
jitter: 0.05
robot: {reach_s: 2.0, carry_s: 3.0}

objects:
  - {name: teacup, start: hand, shape: cylinder, size: [0.04, 0.045], color: [0.93, 0.88, 0.78],
     state: empty, at: [-0.12, 0.22], aliases: [tea cup, empty teacup, cup]}
  - {name: tea_bag, start: hand, shape: box, size: [0.025, 0.02, 0.004], color: [0.72, 0.52, 0.28],
     state: fresh, at: [-0.27, 0.25], aliases: [used tea bag, teabag]}
  - {name: kettle, start: storage, shape: cylinder, size: [0.07, 0.09], color: [0.55, 0.60, 0.68],
     at: [-0.40, 0.12], aliases: [electric kettle, tea kettle]}
  - {name: biscuit_tin, start: storage, shape: cylinder, size: [0.08, 0.035], color: [0.80, 0.18, 0.25],
     at: [0.36, 0.18], aliases: [tin of biscuits, cookie tin, biscuits]}
  - {name: book, start: near_person, shape: box, size: [0.10, 0.14, 0.015], color: [0.10, 0.40, 0.25],
     state: closed, at: [0.10, 0.08], aliases: [novel, paperback]}
  # Desk clutter that differs from day to day.
  - {name: phone, start: gone, shape: box, size: [0.035, 0.07, 0.005], color: [0.05, 0.05, 0.05],
     at: [0.55, -0.10]}
  - {name: reading_glasses, start: gone, shape: box, size: [0.07, 0.025, 0.012], color: [0.45, 0.28, 0.12],
     at: [-0.50, -0.22], aliases: [glasses case]}
  - {name: desk_lamp, start: gone, shape: cylinder, size: [0.05, 0.12], color: [0.95, 0.85, 0.20],
     at: [0.58, -0.28]}

phases:
  - name: sitting_down_to_tea
    steps:
      - {id: enter, do: enter, carrying: [teacup, tea_bag], duration: 4}
      - {id: place_cup, do: place, object: teacup, duration: 2}
      - {id: place_tea_bag, do: place, object: tea_bag, duration: 2}
      - {id: sit_down, do: sit_down, duration: 3}
      - {id: settle, do: idle, duration: 12, activity: looking at the empty cup}
  - name: brewing
    steps:
      - {id: fetch_kettle, do: fetch_from_storage, object: kettle, duration: 6}
      - {id: pour_kettle, do: pour, object: kettle, target: teacup, duration: 7, sets: {teacup: hot}}
      - {id: steep_tea_bag, do: use, object: tea_bag, duration: 20, sets: {tea_bag: used, teacup: tea}}
      - {id: put_back_kettle, do: put_back, object: kettle, duration: 5}
      - {id: cool_tea, do: idle, duration: 8, activity: waiting for the tea to cool}
      - {id: throw_tea_bag, do: throw_away, object: tea_bag, duration: 4}
  - name: reading
    steps:
      - {id: open_book, do: open, object: book, duration: 3}
      - {id: read_first, do: idle, duration: 21, activity: reading the book}
      - {id: sip_first, do: drink, object: teacup, duration: 5}
      - {id: read_second, do: idle, duration: 16, activity: reading the book}
      - {id: fetch_biscuits, do: fetch_from_storage, object: biscuit_tin, duration: 6}
      - {id: eat_biscuits, do: eat, object: biscuit_tin, duration: 15}
      - {id: read_third, do: idle, duration: 20, activity: reading the book}
      - {id: put_back_biscuits, do: put_back, object: biscuit_tin, duration: 5}
      - {id: read_fourth, do: idle, duration: 16, activity: reading the book}
      - {id: sip_last, do: drink, object: teacup, duration: 5, sets: {teacup: empty}}
      - {id: read_last, do: idle, duration: 12, activity: reading the book}
  - name: tidying_up
    steps:
      - {id: close_book, do: close, object: book, duration: 3}
      - {id: set_aside_cup, do: set_aside, object: teacup, duration: 3}
      - {id: stretch, do: idle, duration: 12, activity: stretching}
      - {id: put_back_cup, do: put_back, object: teacup, duration: 5}
      - {id: stand_up, do: stand_up, duration: 3}
      - {id: leave, do: leave, duration: 4}

annotations:
  T1: {from: {kind: sit_down}, note: "seated with an empty cup: the kettle is next"}
  T2: {from: {kind: pour, object: kettle}, note: "cup poured and kettle put down: it can go back"}
  T3: {from: {kind: use, object: tea_bag, state: used}, note: "steeped tea bag left on the desk"}
  T4: {from: {kind: drink, object: teacup}, once: true, note: "first sip of tea: biscuits go with it"}
  T5: {from: {kind: eat, object: biscuit_tin}, note: "done with the biscuits"}
  T6: {from: {kind: set_aside, object: teacup}, note: "empty cup pushed aside"}

variants:
  day1:
    description: A calm afternoon, the routine as written.
  day2:
    description: Slow brewing and a long first stretch of reading; a phone on the desk.
    durations: {settle: 14, steep_tea_bag: 26, cool_tea: 11, read_first: 32, read_second: 12,
                read_third: 16, stretch: 9}
    desk: {phone: desk}
  day3:
    description: A quicker break; the biscuits come soon after the first sip; reading glasses on the desk.
    timing_scale: 0.9
    durations: {settle: 9, steep_tea_bag: 15, read_second: 8, eat_biscuits: 20, read_third: 24,
                read_fourth: 12, stretch: 14}
    desk: {reading_glasses: desk}
  day4:
    description: Long reading, the tin stays out longer; a desk lamp on the desk.
    durations: {settle: 10, cool_tea: 6, read_first: 30, read_second: 20, read_third: 28,
                read_fourth: 30, read_last: 20, stretch: 10}
    desk: {desk_lamp: desk}
  day5:
    description: The shortest break; phone and reading glasses on the desk.
    timing_scale: 0.85
    durations: {settle: 8, steep_tea_bag: 14, read_first: 18, read_second: 11, read_third: 15,
                read_fourth: 14, stretch: 8}
    desk: {phone: desk, reading_glasses: desk}
  biscuits_first:
    description: >-
      Routine change: the person now has biscuits before making tea (fetches the tin right
      after sitting down, eats, puts it back), then brews and reads.
    routine_change: true
    remove: [fetch_biscuits, eat_biscuits, put_back_biscuits]
    insert:
      - {after: settle, step: {id: fetch_biscuits_early, do: fetch_from_storage, object: biscuit_tin, duration: 6}}
      - {after: fetch_biscuits_early, step: {id: eat_biscuits_early, do: eat, object: biscuit_tin, duration: 15}}
      - {after: eat_biscuits_early, step: {id: brush_crumbs, do: idle, duration: 8, activity: brushing off crumbs}}
      - {after: brush_crumbs, step: {id: put_back_biscuits_early, do: put_back, object: biscuit_tin, duration: 5}}
      - {after: put_back_biscuits_early, step: {id: pause_before_tea, do: idle, duration: 9, activity: looking at the empty cup}}
    annotations:
      T4: {from: {kind: sit_down}, note: "the biscuits come first now"}
      T1: {from: {kind: eat, object: biscuit_tin, at: start}, note: "while the biscuits are eaten, the kettle is next"}

days: [day1, day2, day3, day4, day5]
