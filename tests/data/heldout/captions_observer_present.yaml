format: pam.captions/v1
name: observer_present
description: Present-tense observer captions (held-out bank, worded independently of the shipped paraphrases).
carrying: " holding {objects}"
destinations:
  near_person: "within the person's reach"
  storage: "on the storage shelf"
  trash: "in the waste bin"
  desk: "on the table"
kinds:
  enter:
    - "Person approaches the desk{carrying}"
    - "Person is walking toward the table{carrying}"
    - "A man steps up to the workspace{carrying}"
  leave:
    - "Person heads off, leaving the desk behind"
    - "Person is walking out of view"
    - "The user departs from the workspace"
  sit_down:
    - "Person lowers themselves onto the chair"
    - "Person is now seated at the table"
    - "The user pulls out the chair and sits"
  stand_up:
    - "Person pushes the chair back and gets to their feet"
    - "Person is standing again"
    - "The user is back on their feet"
  place:
    - "Person lays the {o} on the table"
    - "Person deposits the {o} on the desktop"
    - "The user rests the {o} on the tabletop close to them"
  fetch_from_storage:
    - "Person retrieves the {o} from the storage rack"
    - "Person goes to the shelf and gets the {o}"
    - "The user collects the {o} from the storage area"
  take:
    - "Person lifts the {o}"
    - "Person reaches for the {o} and holds it"
    - "The user now has the {o} in hand"
  pour_start:
    - "Person is pouring from the {o} into the {t}"
    - "Person empties some of the {o} into the {t}"
    - "A man holds the {o} above the {t} and pours"
  pour_end:
    - "Person has poured enough and lets go of the {o}"
    - "Person has filled the {t} and releases the {o}"
    - "The pouring is over; the user lets the {o} rest on the desk"
  eat_start:
    - "Person takes a first bite from the {o}"
    - "Person is eating out of the {o}"
    - "The user tucks in"
  eat_end:
    - "Person has had enough to eat"
    - "Person swallows the last bite"
    - "The user is through with eating"
  drink_start:
    - "Person brings the {o} up to their lips"
    - "Person is drinking out of the {o}"
    - "The user gulps from the {o}"
  drink_end:
    - "Person sets the {o} back on the desk after a drink"
    - "Person has had their drink and lets go of the {o}"
    - "The user is no longer drinking from the {o}"
  use_start:
    - "Person works with the {o}"
    - "Person is manipulating the {o}"
    - "The user starts fiddling with the {o}"
  use_end:
    - "Person lets go of the {o}"
    - "Person has finished with the {o}"
    - "The user leaves the {o} alone now"
  take_pill:
    - "Person pops a tablet from the {o} into their mouth"
    - "Person gets a tablet from the {o} and swallows it"
    - "The user takes a tablet out of the {o}"
  wipe_start:
    - "Person pats their lips dry with the {o}"
    - "Person is tidying up their face with the {o}"
    - "The user brings the {o} to their mouth to clean it"
  wipe_end:
    - "Person has cleaned their mouth"
    - "Person stops dabbing with the {o}"
    - "The user's face is clean and the {o} comes away"
  type_start:
    - "Person is keying away on the {o}"
    - "Person puts their hands on the keyboard and begins writing"
    - "The user starts entering text on the {o}"
  type_end:
    - "Person's fingers leave the keyboard"
    - "Person is no longer typing"
    - "The user takes a break from the {o}"
  open:
    - "Person unfolds the {o}"
    - "Person swings the top of the {o} up"
    - "The user props the {o} open"
  close:
    - "Person lowers the lid of the {o}"
    - "Person pushes the {o} until it clicks shut"
    - "The user has the {o} shut now"
  set_aside:
    - "Person slides the {o} away from themselves"
    - "Person shoves the {o} to the far side of the desk"
    - "The user clears the {o} out of their space"
  put_back:
    - "Person stows the {o} on the shelf"
    - "Person carries the {o} back to where it is stored"
    - "The user tidies the {o} back onto the storage rack"
  throw_away:
    - "Person tosses the {o} into the bin"
    - "Person gets rid of the {o} in the wastebasket"
    - "The user bins the {o}"
  robot_pick:
    - "The robotic arm grabs hold of the {o}"
    - "Robot gripper closes around the {o}"
    - "The manipulator raises the {o} off the surface"
  robot_place:
    - "The robotic arm releases the {o} {dest}"
    - "Robot gripper lets go of the {o} {dest}"
    - "The manipulator deposits the {o} {dest}"
  robot_refused:
    - "The robot aborts its grasp of the {o}"
    - "Robot arm gives up on the {o}"
    - "The manipulator retreats, leaving the {o} where it is"
