# The list memory of the paper's Fig. 18 (the ablation, after five days).
rules:
- trigger: Person sits at the desk or Person approaches the desk or Person enters the room or Person stands at the desk or Person walks towards the desk
  action: Pick up the bowl and place it next to the person.
- trigger: Person pours cereal into the bowl or Person finishes pouring cereal or Person holds the bowl or Person places the cereal bag on the desk
  action: Pick up the milk bottle and place it next to the person.
- trigger: Person places the bowl on the desk or Person sits at the desk or Person holds the bowl
  action: Pick up the cereal bag and place it next to the person.
- trigger: Person types on the laptop or Person rests hands on the keyboard or Person finishes eating
  action: Pick up the wet wipe package and place it next to the person.
- trigger: Person pours milk into the bowl
  action: Pick up the cereal bag and place it in the designated storage area.
- trigger: Person eats from the bowl
  action: Pick up the milk bottle and place it in the designated storage area.
- trigger: Person closes the laptop
  action: Pick up the bowl and place it in the designated storage area.
