# A day-1 FSM memory (the skeleton of the paper's Fig. 12): four phases, two rules.
initial_state: meal_preparation
states:
- id: meal_preparation
  description: Person is gathering ingredients and preparing food.
  rules:
  - trigger: Person places a bowl on the desk
    action: Pick up the cereal bag and place it next to the person.
  next:
  - to: eating
    on: Person picks up a spoon
- id: eating
  description: Person is consuming the meal.
  rules:
  - trigger: Person opens laptop
    action: Pick up the empty bowl and place it in the designated storage area.
  next:
  - to: working
    on: Person starts typing
- id: working
  description: Person is working on the laptop.
  rules: []
  next:
  - to: leaving
    on: Person closes laptop
- id: leaving
  description: Person is leaving the desk.
  rules: []
  next: []
