# Development routine: writing a letter at the desk (pam.routine/v1).
# Written from docs/routines.md and the schema alone, without reading the system's code.
format: pam.routine/v1
name: letter_writing
description: >-
  An afternoon letter at the desk. The person comes in with a junk-mail flyer, reads it
  and bins it, fetches notepaper and a pen, writes a long letter, then addresses an
  envelope with the same pen, seals it, sticks a stamp on it from the stamp booklet,
  puts the stamps, the pen and the notepaper back and leaves with the finished letter.
tick_hz: 10
jitter: 0.1
robot: {reach_s: 2, carry_s: 3}

catalog:
  name: letter_writing
  tasks:
    - id: T1
      action: Pick up the notepaper and place it next to the person.
      aliases: [writing paper, writing pad, letter paper, note pad]
    - id: T2
      action: Pick up the pen and place it next to the person.
      aliases: [ballpoint pen, biro]
    - id: T3
      action: Pick up the envelope and place it next to the person.
      aliases: [letter envelope]
    - id: T4
      action: Pick up the stamp booklet and place it next to the person.
      aliases: [stamps, booklet of stamps, postage stamps]
    - id: T5
      action: Pick up the stamp booklet and place it in the designated storage area.
      aliases: [stamps, booklet of stamps, postage stamps]
    - id: T6
      action: Pick up the pen and place it in the designated storage area.
      aliases: [ballpoint pen, biro]
    - id: T7
      action: Pick up the flyer and place it in the trash can.
      aliases: [junk mail, leaflet, advertising flyer]

objects:
  # task objects
  - {name: notepaper, start: storage, shape: box, size: [0.10, 0.14, 0.006], color: [0.96, 0.94, 0.84],
     at: [0.00, 0.22], aliases: [writing paper, writing pad, letter paper, note pad]}
  - {name: pen, start: storage, shape: cylinder, size: [0.009, 0.07], color: [0.10, 0.16, 0.62],
     at: [0.17, 0.22], aliases: [ballpoint pen, biro]}
  - {name: envelope, start: storage, shape: box, size: [0.11, 0.055, 0.004], color: [0.80, 0.64, 0.38],
     at: [-0.17, 0.21], aliases: [letter envelope, the letter], state: empty}
  - {name: stamp_booklet, start: storage, shape: box, size: [0.04, 0.03, 0.006], color: [0.86, 0.12, 0.16],
     at: [-0.32, 0.22], aliases: [stamps, booklet of stamps, postage stamps]}
  - {name: flyer, start: hand, shape: box, size: [0.074, 0.105, 0.003], color: [0.68, 0.90, 0.18],
     at: [0.32, 0.20], aliases: [junk mail, leaflet, advertising flyer]}
  # desk clutter, switched on per day by a variant's desk:
  - {name: phone, start: gone, shape: box, size: [0.035, 0.075, 0.005], color: [0.07, 0.07, 0.08],
     at: [0.38, 0.22], aliases: [mobile phone, smartphone]}
  - {name: glasses_case, start: gone, shape: box, size: [0.08, 0.03, 0.02], color: [0.55, 0.20, 0.66],
     at: [-0.40, 0.20], aliases: [spectacle case]}
  - {name: keys, start: gone, shape: box, size: [0.03, 0.02, 0.01], color: [0.66, 0.67, 0.72],
     at: [0.26, 0.20], aliases: [key ring, house keys]}
  - {name: magazine, start: gone, shape: box, size: [0.10, 0.14, 0.008], color: [0.10, 0.70, 0.76],
     at: [-0.26, 0.20], aliases: [weekly magazine]}

phases:
  - name: arrival_and_mail
    steps:
      - {id: enter, do: enter, carrying: [flyer], duration: 3}
      - {id: sit_down, do: sit_down, duration: 2}
      - {id: read_flyer, do: use, object: flyer, duration: 16}
      - {id: ponder, do: idle, activity: pushing the flyer aside and deciding whom to write to, duration: 12}
      - {id: throw_flyer, do: throw_away, object: flyer, duration: 3}
  - name: writing
    steps:
      - {id: fetch_notepaper, do: fetch_from_storage, object: notepaper, duration: 5}
      - {id: think, do: idle, activity: smoothing the sheet and thinking of an opening line, duration: 10}
      - {id: fetch_pen, do: fetch_from_storage, object: pen, duration: 5}
      - {id: write_letter, do: use, object: pen, duration: 68, jitter: 0.15}
      - {id: reread, do: idle, activity: rereading the letter, duration: 24}
  - name: addressing
    steps:
      - {id: fetch_envelope, do: fetch_from_storage, object: envelope, duration: 5}
      - {id: address_envelope, do: use, object: pen, duration: 22, sets: {envelope: addressed}}
      - {id: fold_and_seal, do: use, object: envelope, duration: 12, sets: {envelope: sealed}}
      - {id: fetch_stamps, do: fetch_from_storage, object: stamp_booklet, duration: 5}
      - {id: stick_stamp, do: use, object: stamp_booklet, duration: 6, sets: {envelope: stamped}}
      - {id: check_envelope, do: idle, activity: checking the address and the stamp, duration: 12}
      - {id: put_back_stamps, do: put_back, object: stamp_booklet, duration: 3}
  - name: tidy_up
    steps:
      - {id: put_back_pen, do: put_back, object: pen, duration: 3}
      - {id: put_back_notepaper, do: put_back, object: notepaper, duration: 3}
      - {id: take_envelope, do: take, object: envelope, duration: 2}
  - name: departure
    steps:
      - {id: stand_up, do: stand_up, duration: 2}
      - {id: leave, do: leave, duration: 3}

annotations:
  T1: {from: {kind: sit_down}, note: paper is wanted as soon as the person sits; the flyer is read meanwhile}
  T2: {from: {kind: sit_down}, note: opens with T1 (T1 wins while both are open); labels once the notepaper is there}
  T3: {from: {kind: use, object: pen}, occurrence: 1, note: the letter is written; an envelope is next}
  T4: {from: {kind: use, object: pen}, occurrence: 2, note: the envelope is addressed; the stamps are next}
  T5: {from: {kind: use, object: stamp_booklet}, note: the stamp is on; the booklet is no longer needed}
  T6: {from: {kind: use, object: pen}, occurrence: 2, note: after addressing the pen is done; not after the letter}
  T7: {from: {kind: use, object: flyer}, note: the flyer is junk once read}

variants:
  day1:
    description: the routine as written, the phone lying on the desk
    desk: {phone: desk}
  day2:
    description: a slow, careful day; a long letter and a long reread; glasses case and magazine on the desk
    timing_scale: 1.2
    durations: {write_letter: 95, reread: 38, ponder: 4}
    desk: {glasses_case: desk, magazine: desk}
  day3:
    description: a message arrives after the reread and the phone is checked (inserted steps); the flyer is binned at once
    durations: {ponder: 2, read_flyer: 8, check_envelope: 5}
    desk: {phone: desk, keys: desk}
    insert:
      - {after: reread, step: {id: check_phone, do: use, object: phone, duration: 18}}
      - {after: check_phone, step: {id: set_aside_phone, do: set_aside, object: phone, duration: 2}}
  day4:
    description: the pen is fetched before the notepaper (two steps swap); a short note but a long hesitation before the stamps go back
    durations: {write_letter: 50, think: 14, check_envelope: 22}
    desk: {keys: desk, glasses_case: desk}
    move: [{step: fetch_pen, before: fetch_notepaper}]
  day5:
    description: brisk handling (everything else quicker) though the letter itself runs long; the reread is a glance, but choosing whom to write to and the final check take long; a cluttered desk
    timing_scale: 0.85
    durations: {write_letter: 80, reread: 8, ponder: 20, check_envelope: 16}
    desk: {phone: desk, keys: desk, magazine: desk}
  envelope_first:
    routine_change: true
    description: >-
      the person now addresses the envelope before writing the letter, after recalling the
      address; the envelope is wanted right after the pen, and the second use of the pen
      (now the letter) is what ends the pen's use
    insert:
      - {after: fetch_pen, step: {id: recall_address, do: idle, activity: recalling the friend's new address, duration: 8}}
    move:
      - {step: fetch_envelope, after: recall_address}
      - {step: address_envelope, after: fetch_envelope}
    desk: {phone: desk}
    annotations:
      T3: {from: {kind: fetch_from_storage, object: pen}, note: after the pen the envelope is addressed first}

days: [day1, day2, day3, day4, day5]
