# Scenario A: the paper's desk routine (section 4.1, appendix A.1, Table 2, Fig. 8).
# The person enters with a bowl, pours cereal then milk, eats, sets the bowl aside and
# works on the laptop, wipes their mouth with a wet wipe and leaves it on the desk, and
# leaves. Durations (seconds) are calibrated so that the five days have the shape of
# Table 2 (207-281 frames at 1 fps, about half NO_ACT); see docs/routines.md.
format: pam.routine/v1
name: scenario_a
description: Cereal breakfast at the desk, then laptop work (the paper's Scenario A).
catalog: scenario_a
tick_hz: 10
jitter: 0.05
robot: {reach_s: 2.0, carry_s: 3.0}

objects:
  - {name: bowl, start: hand, shape: cylinder, size: [0.075, 0.035], color: [0.20, 0.45, 0.90],
     state: empty, at: [-0.15, 0.22], aliases: [empty bowl, cereal bowl]}
  - {name: cereal, start: storage, shape: box, size: [0.05, 0.03, 0.10], color: [0.95, 0.70, 0.10],
     at: [-0.42, 0.24], aliases: [cereal box, cereal bag]}
  - {name: milk, start: storage, shape: box, size: [0.035, 0.035, 0.09], color: [0.96, 0.96, 0.96],
     at: [-0.31, 0.10], aliases: [milk bottle, milk carton]}
  - {name: wet_wipe, start: desk, shape: box, size: [0.05, 0.04, 0.006], color: [0.95, 0.45, 0.70],
     state: fresh, at: [0.42, 0.20], aliases: [used wet wipe, wipe]}
  - {name: laptop, start: near_person, shape: laptop, size: [0.17, 0.12, 0.01],
     color: [0.22, 0.22, 0.26], state: closed, at: [0.14, 0.06]}
  - {name: medicine, start: storage, shape: cylinder, size: [0.025, 0.045], color: [0.85, 0.12, 0.12],
     at: [-0.52, 0.08], aliases: [medicine bottle, pill bottle]}
  # Desk clutter that differs from day to day (Fig. 8: the desk state varies).
  - {name: mug, start: gone, shape: cylinder, size: [0.04, 0.05], color: [0.15, 0.70, 0.30],
     at: [-0.55, -0.05]}
  - {name: phone, start: gone, shape: box, size: [0.035, 0.07, 0.005], color: [0.05, 0.05, 0.05],
     at: [0.55, -0.10]}
  - {name: notebook, start: gone, shape: box, size: [0.10, 0.14, 0.008], color: [0.55, 0.25, 0.70],
     at: [-0.40, -0.20]}

phases:
  - name: arrival
    steps:
      - {id: enter, do: enter, carrying: [bowl], duration: 4}
      - {id: place_bowl, do: place, object: bowl, duration: 2}
      - {id: sit_down, do: sit_down, duration: 3}
      - {id: settle, do: idle, duration: 12, activity: looking at the empty bowl}
  - name: meal_preparation
    steps:
      - {id: fetch_cereal, do: fetch_from_storage, object: cereal, duration: 6}
      - {id: pour_cereal, do: pour, object: cereal, target: bowl, duration: 8, sets: {bowl: cereal}}
      - {id: after_cereal, do: idle, duration: 5, activity: looking at the bowl}
      - {id: put_back_cereal, do: put_back, object: cereal, duration: 6}
      - {id: before_milk, do: idle, duration: 7, activity: looking around}
      - {id: fetch_milk, do: fetch_from_storage, object: milk, duration: 6}
      - {id: pour_milk, do: pour, object: milk, target: bowl, duration: 6, sets: {bowl: cereal with milk}}
  - name: eating
    steps:
      - {id: eat_first, do: eat, object: bowl, duration: 34}
      - {id: put_back_milk, do: put_back, object: milk, duration: 5}
      - {id: eat_rest, do: eat, object: bowl, duration: 50, sets: {bowl: empty}}
      - {id: set_aside_bowl, do: set_aside, object: bowl, duration: 3}
  - name: working
    steps:
      - {id: open_laptop, do: open, object: laptop, duration: 3}
      - {id: type_first, do: type, object: laptop, duration: 32}
      - {id: put_back_bowl, do: put_back, object: bowl, duration: 5}
      - {id: type_more, do: type, object: laptop, duration: 40}
      - {id: take_wipe, do: take, object: wet_wipe, duration: 3}
      - {id: wipe_mouth, do: wipe, object: wet_wipe, duration: 5, sets: {wet_wipe: used}}
      - {id: leave_wipe, do: place, object: wet_wipe, duration: 2}
      - {id: type_last, do: type, object: laptop, duration: 24}
      - {id: close_laptop, do: close, object: laptop, duration: 3}
  - name: leaving
    steps:
      - {id: stand_up, do: stand_up, duration: 3}
      - {id: leave, do: leave, duration: 4}

# When each task of the catalogue is the natural intervention (until the person does it).
annotations:
  T1: {from: {kind: sit_down}, note: "bowl on the desk, person seated: cereal is next"}
  T2: {from: {kind: pour, object: cereal, at: start}, note: "pouring cereal signals that milk follows"}
  T3: {from: {kind: pour, object: cereal}, note: "cereal poured and put down"}
  T4: {from: {kind: pour, object: milk}, note: "milk poured and put down"}
  T5: {from: {kind: set_aside, object: bowl}, note: "empty bowl pushed aside"}
  T6: {from: {kind: place, object: wet_wipe}, note: "used wipe left on the desk"}

variants:
  day1:
    description: Table 2 day 1 (281 frames); a long meal with the milk left out.
  day2:
    description: Table 2 day 2; a mug on the desk.
    durations: {settle: 11, pour_cereal: 9, after_cereal: 6, before_milk: 12, eat_first: 18,
                eat_rest: 60, type_first: 21, type_more: 42, type_last: 13}
    desk: {mug: desk}
  day3:
    description: Table 2 day 3; the milk goes back quickly; a phone on the desk.
    durations: {settle: 9, after_cereal: 6, before_milk: 9, eat_first: 8, eat_rest: 67,
                type_first: 11, type_more: 45, type_last: 4}
    desk: {phone: desk}
  day4:
    description: Table 2 day 4; a faster morning; a notebook on the desk.
    timing_scale: 0.9
    durations: {settle: 8, pour_cereal: 8, after_cereal: 5, before_milk: 9, eat_first: 16,
                eat_rest: 52, type_first: 13, type_more: 37, type_last: 8}
    desk: {notebook: desk}
  day5:
    description: Table 2 day 5; the fastest day; mug and phone on the desk.
    timing_scale: 0.85
    durations: {settle: 7, pour_cereal: 7, after_cereal: 4, put_back_cereal: 5, before_milk: 7,
                eat_first: 13, eat_rest: 48, type_first: 18, type_more: 36, type_last: 9}
    desk: {mug: desk, phone: desk}
  pill_before_eating:
    description: >-
      Routine change (paper section 4.4): after sitting down the person takes a pill from
      the medicine bottle before preparing the cereal.
    routine_change: true
    insert:
      - {after: sit_down, step: {id: fetch_medicine, do: fetch_from_storage, object: medicine, duration: 5}}
      - {after: fetch_medicine, step: {id: take_pill, do: take_pill, object: medicine, duration: 6}}
      - {after: take_pill, step: {id: put_back_medicine, do: put_back, object: medicine, duration: 5}}
    annotations:
      T1: {from: {kind: put_back, object: medicine}, note: "the pill comes first now, then cereal"}

days: [day1, day2, day3, day4, day5]
