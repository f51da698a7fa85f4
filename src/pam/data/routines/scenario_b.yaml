# Scenario B: the medication break of appendix D.1 (Fig. 20). The person enters
# empty-handed, takes a pill with water, then drinks a can of Coke while working on the
# laptop, throws the empty can away and leaves. Intent cues are weak: nothing on the desk
# says which object comes next.
format: pam.routine/v1
name: scenario_b
description: A short medication break, then laptop work with a Coke (the paper's Scenario B).
catalog: scenario_b
tick_hz: 10
jitter: 0.05
robot: {reach_s: 2.0, carry_s: 3.0}

objects:
  - {name: medicine, start: storage, shape: cylinder, size: [0.025, 0.045], color: [0.85, 0.12, 0.12],
     at: [-0.20, 0.20], aliases: [medicine bottle, pill bottle, pills]}
  - {name: water, start: storage, shape: cylinder, size: [0.032, 0.10], color: [0.35, 0.75, 0.95],
     at: [-0.34, 0.20], aliases: [water bottle]}
  - {name: coke, start: storage, shape: cylinder, size: [0.033, 0.06], color: [0.75, 0.05, 0.10],
     at: [0.42, 0.20], aliases: [coke can, empty coke can, can of coke]}
  - {name: laptop, start: near_person, shape: laptop, size: [0.17, 0.12, 0.01],
     color: [0.22, 0.22, 0.26], state: closed, at: [0.12, 0.06]}
  - {name: mug, start: gone, shape: cylinder, size: [0.04, 0.05], color: [0.15, 0.70, 0.30],
     at: [-0.55, -0.05]}
  - {name: phone, start: gone, shape: box, size: [0.035, 0.07, 0.005], color: [0.05, 0.05, 0.05],
     at: [0.55, -0.10]}
  - {name: notebook, start: gone, shape: box, size: [0.10, 0.14, 0.008], color: [0.55, 0.25, 0.70],
     at: [-0.40, -0.20]}

phases:
  - name: arrival
    steps:
      - {id: enter, do: enter, duration: 4}
      - {id: sit_down, do: sit_down, duration: 3}
      - {id: settle, do: idle, duration: 10, activity: sitting still}
  - name: medication
    steps:
      - {id: fetch_medicine, do: fetch_from_storage, object: medicine, duration: 6}
      - {id: take_pill, do: take_pill, object: medicine, duration: 5}
      - {id: hold_pill, do: idle, duration: 4, activity: holding the pill}
      - {id: fetch_water, do: fetch_from_storage, object: water, duration: 6}
      - {id: drink_water, do: drink, object: water, duration: 5, sets: {water: opened}}
      - {id: after_pill, do: idle, duration: 6, activity: resting}
      - {id: put_back_medicine, do: put_back, object: medicine, duration: 5}
      - {id: check_phone, do: idle, duration: 4, activity: looking at the laptop}
      - {id: put_back_water, do: put_back, object: water, duration: 5}
  - name: working
    steps:
      - {id: open_laptop, do: open, object: laptop, duration: 3}
      - {id: type_first, do: type, object: laptop, duration: 25}
      - {id: fetch_coke, do: fetch_from_storage, object: coke, duration: 6}
      - {id: drink_coke, do: drink, object: coke, duration: 6, sets: {coke: opened}}
      - {id: type_second, do: type, object: laptop, duration: 40}
      - {id: finish_coke, do: drink, object: coke, duration: 6, sets: {coke: empty}}
      - {id: type_third, do: type, object: laptop, duration: 22}
      - {id: throw_can, do: throw_away, object: coke, duration: 5}
      - {id: type_last, do: type, object: laptop, duration: 30}
      - {id: close_laptop, do: close, object: laptop, duration: 3}
  - name: leaving
    steps:
      - {id: stand_up, do: stand_up, duration: 3}
      - {id: leave, do: leave, duration: 4}

annotations:
  T1: {from: {kind: sit_down}, note: "seated, empty-handed: the medicine comes first (habit)"}
  T2: {from: {kind: take_pill, object: medicine, at: start}, note: "a pill needs water"}
  T3: {from: {kind: drink, object: water}, note: "pill swallowed: the bottle can go"}
  T4: {from: {kind: drink, object: water}, note: "done drinking water"}
  T5: {from: {kind: type, object: laptop, at: start}, once: true, note: "working: the Coke comes with work"}
  T6: {from: {kind: drink, object: coke, state: empty}, note: "the can is empty"}

variants:
  day1:
    description: A calm first day.
  day2:
    description: Slower medication, a mug on the desk.
    durations: {settle: 12, hold_pill: 6, after_pill: 8, type_first: 30, type_third: 18}
    desk: {mug: desk}
  day3:
    description: Quick pill, a long work stretch; a phone on the desk.
    timing_scale: 0.9
    durations: {settle: 8, hold_pill: 3, type_first: 20, type_second: 50, type_third: 26}
    desk: {phone: desk}
  day4:
    description: The can sits empty for longer; a notebook on the desk.
    durations: {settle: 9, after_pill: 4, type_first: 22, type_third: 30, type_last: 20}
    desk: {notebook: desk}
  day5:
    description: The fastest day; mug and phone on the desk.
    timing_scale: 0.85
    durations: {settle: 7, hold_pill: 3, type_first: 18, type_third: 15}
    desk: {mug: desk, phone: desk}
  water_first:
    description: >-
      Routine change: the person now fetches the water before the medicine (reordered),
      so water is the first need after sitting down.
    routine_change: true
    move:
      - {step: fetch_water, after: settle}
      - {step: hold_pill, after: fetch_water}
    annotations:
      T2: {from: {kind: sit_down}, note: "water comes first now"}
      T1: {from: {kind: fetch_from_storage, object: water}, note: "the medicine follows the water"}

days: [day1, day2, day3, day4, day5]
