# Scenario A, the paper's desk routine (appendix A.3): cereal, milk, bowl, wet wipe.
name: scenario_a
tasks:
  - id: T1
    action: Pick up the cereal and place it next to the person.
    aliases: [cereal bag, cereal box]
  - id: T2
    action: Pick up the milk and place it next to the person.
    aliases: [milk bottle, milk carton]
  - id: T3
    action: Pick up the cereal and place it in the designated storage area.
    aliases: [cereal bag, cereal box]
  - id: T4
    action: Pick up the milk and place it in the designated storage area.
    aliases: [milk bottle, milk carton]
  - id: T5
    action: Pick up the bowl and place it in the designated storage area.
    aliases: [empty bowl, cereal bowl]
  - id: T6
    action: Pick up the used wet wipe and place it in the trash can.
    aliases: [wet wipe, wipe]
