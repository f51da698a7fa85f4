format: pam.routine/v1
name: craft_evening
description: >-
  An evening scale-model building session at the desk. The person opens a plastic model
  kit, cuts the parts off the sprue with side cutters, throws the empty sprue away, glues
  the hull halves with plastic cement, sands the seams while the cement sets, glues the
  small details and tidies the tools away. The cement bottle is closed twice: once to let
  the hull dry (the sanding stick is wanted next) and once when the gluing is over (the
  cement can go back to the shelf).

catalog:
  name: craft_evening
  tasks:
    - id: C1
      action: Pick up the sprue cutter and place it next to the person.
      aliases: [hand over the side cutters, bring the nippers to the person]
    - id: C2
      action: Pick up the plastic cement and place it next to the person.
      aliases: [bring the glue bottle over, hand the person the model glue]
    - id: C3
      action: Pick up the empty sprue frame and place it in the trash can.
      aliases: [bin the plastic runner, throw away the empty sprue]
    - id: C4
      action: Pick up the sanding stick and place it next to the person.
      aliases: [hand over the sanding file, bring the emery stick]
    - id: C5
      action: Pick up the sanding stick and place it in the designated storage area.
      aliases: [put the sanding file away, return the emery stick to the shelf]
    - id: C6
      action: Pick up the plastic cement and place it in the designated storage area.
      aliases: [put the glue bottle away, return the model glue to the shelf]
    - id: C7
      action: Pick up the sprue cutter and place it in the designated storage area.
      aliases: [put the side cutters away, return the nippers to the shelf]

tick_hz: 10
jitter: 0.12
robot: {reach_s: 2, carry_s: 3}

objects:
  - {name: model_kit, start: desk, shape: box, size: [0.12, 0.08, 0.03], color: [0.18, 0.32, 0.78],
     at: [0.0, 0.10], aliases: [kit box, model kit box], state: closed}
  - {name: sprue_frame, start: desk, shape: box, size: [0.08, 0.05, 0.005], color: [0.62, 0.64, 0.60],
     at: [0.22, 0.06], aliases: [sprue, empty sprue frame, plastic runner], state: ""}
  - {name: sprue_cutter, start: storage, shape: box, size: [0.06, 0.015, 0.01], color: [0.88, 0.12, 0.14],
     at: [0.30, 0.22], aliases: [side cutters, nippers], state: ""}
  - {name: plastic_cement, start: storage, shape: cylinder, size: [0.018, 0.04], color: [0.98, 0.52, 0.08],
     at: [-0.26, 0.22], aliases: [glue bottle, cement bottle, model glue], state: closed}
  - {name: sanding_stick, start: storage, shape: box, size: [0.07, 0.008, 0.006], color: [0.86, 0.76, 0.56],
     at: [0.10, 0.26], aliases: [sanding file, emery stick], state: ""}
  # clutter, placed by some day variants
  - {name: phone, start: gone, shape: box, size: [0.035, 0.07, 0.005], color: [0.07, 0.07, 0.09],
     at: [-0.34, 0.05], aliases: [smartphone], state: ""}
  - {name: reading_glasses, start: gone, shape: box, size: [0.06, 0.02, 0.01], color: [0.55, 0.20, 0.66],
     at: [-0.12, 0.18], aliases: [glasses], state: ""}

phases:
  - name: arrival
    steps:
      - {id: enter, do: enter, duration: 4}
      - {id: sit_down, do: sit_down, duration: 3}
      - {id: open_kit, do: open, object: model_kit, duration: 3}
      - {id: read_instructions, do: idle, duration: 14, activity: reads the kit's instruction sheet and finds the first assembly step}
  - name: cutting
    steps:
      - {id: fetch_cutter, do: fetch_from_storage, object: sprue_cutter, duration: 6}
      - {id: take_sprue, do: take, object: sprue_frame, duration: 3}
      - {id: cut_parts, do: use, object: sprue_cutter, duration: 40}
      - {id: set_aside_cutter, do: set_aside, object: sprue_cutter, duration: 2}
      - {id: set_aside_sprue, do: set_aside, object: sprue_frame, duration: 2}
      - {id: sort_parts, do: idle, duration: 12, activity: sorts the cut parts on the mat by their part numbers}
      - {id: throw_away_sprue, do: throw_away, object: sprue_frame, duration: 5}
  - name: gluing
    steps:
      - {id: fetch_cement, do: fetch_from_storage, object: plastic_cement, duration: 6}
      - {id: open_cement, do: open, object: plastic_cement, duration: 3}
      - {id: glue_hull, do: use, object: plastic_cement, duration: 28}
      - {id: close_cement_dry, do: close, object: plastic_cement, duration: 2}
      - {id: wait_dry, do: idle, duration: 18, activity: presses the glued hull halves together while the cement sets}
  - name: sanding
    steps:
      - {id: fetch_sanding, do: fetch_from_storage, object: sanding_stick, duration: 6}
      - {id: sand_seams, do: use, object: sanding_stick, duration: 24}
      - {id: set_aside_sanding, do: set_aside, object: sanding_stick, duration: 2}
      - {id: dust_off, do: idle, duration: 9, activity: blows the sanding dust off the hull and checks the seam}
      - {id: put_back_sanding, do: put_back, object: sanding_stick, duration: 5}
  - name: detailing
    steps:
      - {id: open_cement_again, do: open, object: plastic_cement, duration: 3}
      - {id: glue_details, do: use, object: plastic_cement, duration: 20}
      - {id: close_cement_final, do: close, object: plastic_cement, duration: 2}
      - {id: clean_fingers, do: idle, duration: 8, activity: rubs a smear of dried cement off the fingertips and looks over the glued details}
      - {id: put_back_cement, do: put_back, object: plastic_cement, duration: 5}
  - name: wrap_up
    steps:
      - {id: close_kit, do: close, object: model_kit, duration: 3}
      - {id: admire, do: idle, duration: 12, activity: turns the finished hull in the lamp light}
      - {id: put_back_cutter, do: put_back, object: sprue_cutter, duration: 5}
      - {id: stand_up, do: stand_up, duration: 3}
      - {id: leave, do: leave, duration: 4}

annotations:
  C1:
    from: {kind: open, object: model_kit}
    once: true
    note: once the kit box is open the person is about to cut parts off the sprue and needs the cutter
  C2:
    from: {kind: set_aside, object: sprue_cutter}
    once: true
    note: the cutter laid down after cutting means the gluing comes next; not opened when the cement is already on the desk
  C3:
    from: {kind: set_aside, object: sprue_frame}
    note: the empty sprue left on the desk after all parts are cut off is rubbish
  C4:
    from: {kind: close, object: plastic_cement}
    occurrence: 1
    note: the first time the cement is closed the hull is drying and the seams get sanded next
  C5:
    from: {kind: set_aside, object: sanding_stick}
    note: the sanding is finished once the stick is laid down; it is not needed again tonight
  C6:
    from: {kind: close, object: plastic_cement}
    occurrence: 2
    note: the second closing of the cement ends the gluing for the evening, so the bottle can go back
  C7:
    from: {kind: close, object: model_kit}
    once: true
    note: closing the kit box ends the session; the cutter lying on the desk can go back to storage

variants:
  day1:
    description: the routine as written
  day2:
    description: a slow, careful evening; the instructions take a while and the hull dries longer; the phone lies on the desk
    timing_scale: 1.15
    durations: {read_instructions: 22, wait_dry: 26}
    desk: {phone: desk}
  day3:
    description: a quick evening; many small parts to cut, only a light sanding
    timing_scale: 0.85
    durations: {cut_parts: 55, sand_seams: 12, admire: 6}
  day4:
    description: a fiddly hull that takes long to glue but sets fast; reading glasses on the desk
    durations: {glue_hull: 38, wait_dry: 10, sort_parts: 8, glue_details: 14}
    desk: {reading_glasses: desk}
  day5:
    description: parts sorted slowly, little dusting, long detail gluing; the phone beside the person
    timing_scale: 0.95
    durations: {sort_parts: 20, dust_off: 5, glue_details: 30}
    desk: {phone: near_person}
  repair_first:
    description: >-
      a part broke off last night's model, so the person glues it back right after sitting
      down and leaves the cement on the desk; the later fetch of the cement is skipped and
      the cement closings shift by one (the repair closing calls for no help)
    routine_change: true
    insert:
      - {after: sit_down, step: {id: fetch_cement_repair, do: fetch_from_storage, object: plastic_cement, duration: 6}}
      - {after: fetch_cement_repair, step: {id: open_cement_repair, do: open, object: plastic_cement, duration: 3}}
      - {after: open_cement_repair, step: {id: glue_repair, do: use, object: plastic_cement, duration: 15}}
      - {after: glue_repair, step: {id: close_cement_repair, do: close, object: plastic_cement, duration: 2}}
    annotations:
      C4:
        from: {kind: close, object: plastic_cement}
        occurrence: 2
        note: the hull-drying closing is now the second one
      C6:
        from: {kind: close, object: plastic_cement}
        occurrence: 3
        note: the end of the gluing is now the third closing

days: [day1, day2, day3, day4, day5]
