# The FSM memory of the paper's Fig. 17 (Scenario A after five days of reflection).
initial_state: meal_preparation
states:
- id: meal_preparation
  description: Person is gathering ingredients and preparing food.
  rules:
  - trigger: Person places a bowl on the desk or Person sits down at the desk
    action: Pick up the cereal bag and place it next to the person.
  - trigger: Person pours cereal into the bowl or Person places the cereal bag on the desk
    action: Pick up the milk bottle and place it next to the person.
  - trigger: Person reaches for the milk bottle or Person finishes pouring cereal or Person places the cereal bag on the desk
    action: Pick up the cereal bag and place it in the designated storage area.
  - trigger: Person picks up a spoon or Person finishes pouring milk or Person places the milk bottle on the desk
    action: Pick up the milk bottle and place it in the designated storage area.
  next:
  - to: eating
    'on': Person picks up a spoon
- id: eating
  description: Person is consuming the meal.
  rules:
  - trigger: Person opens laptop or Person puts down the spoon or Person places the empty bowl on the desk
    action: Pick up the empty bowl and place it in the designated storage area.
  next:
  - to: working
    'on': Person starts typing
- id: working
  description: Person is working on the laptop.
  rules: []
  next:
  - to: cleaning_break
    'on': Person reaches for wet wipes
  - to: leaving
    'on': Person closes laptop
- id: cleaning_break
  description: Person is cleaning hands after eating.
  rules:
  - trigger: Person starts typing or Person finishes wiping or Person places the used wet wipe on the desk
    action: Pick up the used wet wipe and place it in the trash can.
  next:
  - to: working
    'on': Person types on the laptop
- id: leaving
  description: Person is leaving the desk.
  rules: []
  next: []
