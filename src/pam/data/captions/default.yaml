# The simulator's default caption bank: how its perception module words each event kind.
# A caption bank is data (pam.captions/v1, docs/routines.md#caption-banks); pass another with
# `pam sim generate --captions FILE` or `pam eval --captions FILE`. Placeholders: {o} the main
# object, {t} a pour's target, {dest} where the robot put something (robot_place), {carrying}
# (enter) the `carrying` suffix below, or nothing.
format: pam.captions/v1
name: default
description: The simulator's own wording, three phrasings per kind.
carrying: " carrying {objects}"
destinations:
  near_person: "next to the person"
  storage: "in the storage area"
  trash: "in the trash can"
  desk: "on the desk"
kinds:
  enter:
    - "Person walks up to the desk{carrying}"
    - "Person arrives at the desk{carrying}"
    - "Someone comes to the desk{carrying}"
  leave:
    - "Person leaves the desk"
    - "Person walks away from the desk"
    - "The person exits the scene"
  sit_down:
    - "Person sits down at the desk"
    - "Person takes a seat at the desk"
    - "Person settles into the chair"
  stand_up:
    - "Person stands up"
    - "Person gets up from the chair"
    - "Person rises from the seat"
  place:
    - "Person places the {o} on the desk"
    - "Person puts the {o} down on the desk"
    - "Person sets the {o} down in front of them"
  fetch_from_storage:
    - "Person takes the {o} from the storage corner"
    - "Person grabs the {o} from storage"
    - "Person brings the {o} over from the shelf"
  take:
    - "Person picks up the {o}"
    - "Person takes the {o}"
    - "Person grabs the {o}"
  pour_start:
    - "Person starts pouring {o} into the {t}"
    - "Person begins to pour the {o} into the {t}"
    - "Person tilts the {o} over the {t}"
  pour_end:
    - "Person finishes pouring {o}"
    - "Person is done pouring the {o}"
    - "Person stops pouring and puts the {o} down"
  eat_start:
    - "Person starts eating from the {o}"
    - "Person begins to eat"
    - "Person digs into the {o}"
  eat_end:
    - "Person finishes eating"
    - "Person stops eating"
    - "Person is done with the {o}"
  drink_start:
    - "Person drinks from the {o}"
    - "Person takes a sip of the {o}"
    - "Person raises the {o} to drink"
  drink_end:
    - "Person puts the {o} down after drinking"
    - "Person stops drinking"
    - "Person lowers the {o}"
  use_start:
    - "Person uses the {o}"
    - "Person handles the {o}"
    - "Person is busy with the {o}"
  use_end:
    - "Person puts the {o} down"
    - "Person is done with the {o}"
    - "Person stops using the {o}"
  take_pill:
    - "Person takes a pill from the {o}"
    - "Person shakes a pill out of the {o}"
    - "Person swallows a pill from the {o}"
  wipe_start:
    - "Person wipes their mouth with the {o}"
    - "Person uses the {o} on their face"
    - "Person starts wiping with the {o}"
  wipe_end:
    - "Person finishes wiping"
    - "Person is done wiping their mouth"
    - "Person lowers the {o}"
  type_start:
    - "Person starts typing on the {o}"
    - "Person begins working on the {o}"
    - "Person types on the {o}"
  type_end:
    - "Person stops typing"
    - "Person pauses their work on the {o}"
    - "Person takes their hands off the {o}"
  open:
    - "Person opens the {o}"
    - "Person flips the {o} open"
    - "Person lifts the lid of the {o}"
  close:
    - "Person closes the {o}"
    - "Person shuts the {o}"
    - "Person folds the {o} closed"
  set_aside:
    - "Person pushes the {o} aside"
    - "Person sets the {o} aside"
    - "Person moves the {o} out of the way"
  put_back:
    - "Person puts the {o} back in storage"
    - "Person returns the {o} to the storage corner"
    - "Person puts the {o} away"
  throw_away:
    - "Person throws the {o} in the trash"
    - "Person discards the {o}"
    - "Person drops the {o} into the trash can"
  robot_pick:
    - "The robot picks up the {o}"
    - "Robot grasps the {o}"
    - "The arm lifts the {o}"
  robot_place:
    - "The robot places the {o} {dest}"
    - "Robot puts the {o} down {dest}"
    - "The arm sets the {o} {dest}"
  robot_refused:
    - "The robot stops short of the {o}"
    - "Robot backs off from the {o}"
    - "The arm withdraws without the {o}"
