# Scenario B, the medication routine (appendix D.1): medicine, water, Coke.
name: scenario_b
tasks:
  - id: T1
    action: Pick up the medicine bottle and place it next to the person.
    aliases: [medicine, pill bottle, pills]
  - id: T2
    action: Pick up the water bottle and place it next to the person.
    aliases: [water]
  - id: T3
    action: Pick up the medicine bottle and place it in the designated storage area.
    aliases: [medicine, pill bottle, pills]
  - id: T4
    action: Pick up the water bottle and place it in the designated storage area.
    aliases: [water]
  - id: T5
    action: Pick up the Coke can and place it next to the person.
    aliases: [coke, can of coke]
  - id: T6
    action: Pick up the empty Coke can and place it in the trash can.
    aliases: [coke can, coke, can of coke, empty can]
