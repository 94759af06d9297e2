# The semgest default gesture library: our own gestures, text and motion.
# Format: semgest/library/inventory.py (this file) and semgest/library/authoring.py (motions/).
# Each gesture's clips are variants of one authored keyframe clip: the other hand (mirror),
# or a smaller, quicker version (amplitude, tempo).
name: semgest-default
description: Authored everyday co-speech gestures
version: 1
fps: 60
gestures:
- id: point_you
  label: POINT AT YOU
  category: pointing
  description: The arm reaches forward and the index finger points straight at the listener.
  meaning: 'Picks out the person being addressed: you, your part, your turn.'
  examples:
  - You are the one who made this happen.
  - Now it is your turn to decide.
  - I am asking you, not anyone else.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/pointing.yaml#point_you}
  - {name: left, authored: motions/pointing.yaml#point_you, mirror: true}
- id: point_me
  label: POINT AT MYSELF
  category: pointing
  description: The index finger turns back and points at the speaker's own chest.
  meaning: 'Refers to the speaker: me, my view, my own experience.'
  examples:
  - That was my mistake, not theirs.
  - Let me tell you what I did.
  - Me? I would never say that.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/pointing.yaml#point_me}
  - {name: left, authored: motions/pointing.yaml#point_me, mirror: true}
- id: point_there
  label: POINT OVER THERE
  category: pointing
  description: The arm swings out to the side and the index points into the distance, head following.
  meaning: 'Places something at a location away from the speakers: over there, that place, those people.'
  examples:
  - The station is just over there.
  - They were sitting at that table in the corner.
  - Go that way and you will find it.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/pointing.yaml#point_there}
  - {name: left, authored: motions/pointing.yaml#point_there, mirror: true}
- id: point_up
  label: POINT UPWARDS
  category: pointing
  description: The hand rises beside the head with the index finger pointing to the sky; the gaze
    lifts.
  meaning: 'Something above: upstairs, the sky, a higher level, going up.'
  examples:
  - The office is two floors up.
  - Look up at the stars tonight.
  - Prices went way up this year.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/pointing.yaml#point_up}
  - {name: left, authored: motions/pointing.yaml#point_up, mirror: true}
- id: point_down
  label: POINT DOWN HERE
  category: pointing
  description: The index finger points down in front of the body with a short downward jab.
  meaning: 'Here and now: this place, this moment, right here.'
  examples:
  - We need to fix this right here, right now.
  - This is where it all started.
  - Put it down here, please.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/pointing.yaml#point_down}
  - {name: left, authored: motions/pointing.yaml#point_down, mirror: true}
- id: point_back
  label: THUMB OVER THE SHOULDER
  category: pointing
  description: The thumb of a loose fist jerks back over the shoulder while the head turns slightly.
  meaning: 'Something behind the speaker, or in the past: back then, behind us.'
  examples:
  - That was years ago, way back.
  - Those problems are behind us now.
  - He is somewhere back there in the line.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/pointing.yaml#point_back}
  - {name: left, authored: motions/pointing.yaml#point_back, mirror: true}
- id: point_head
  label: TAP THE TEMPLE
  category: pointing
  description: The index finger touches the side of the head and taps it.
  meaning: 'Thinking, memory and cleverness: use your head, I remember, smart.'
  examples:
  - You have to think before you act.
  - I keep it all up here.
  - That was a really clever move.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/pointing.yaml#point_head}
  - {name: left, authored: motions/pointing.yaml#point_head, mirror: true}
- id: point_eye
  label: POINT TO THE EYE
  category: pointing
  description: The index finger rises to point at the speaker's own eye.
  meaning: 'Seeing and watching: I saw it myself, keep an eye on it.'
  examples:
  - I saw it with my own eyes.
  - Keep an eye on the numbers.
  - Watch closely now.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/pointing.yaml#point_eye}
  - {name: left, authored: motions/pointing.yaml#point_eye, mirror: true}
- id: point_far
  label: POINT FAR AWAY
  category: pointing
  description: The arm stretches high and forward, the index pointing into the far distance.
  meaning: 'A place or a goal that is far off: way over there, the distant future.'
  examples:
  - The mountains are far, far away.
  - Our goal is still a long way ahead.
  - Somewhere out there is the answer.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/pointing.yaml#point_far}
  - {name: left, authored: motions/pointing.yaml#point_far, mirror: true}
- id: count_one
  label: COUNT ONE
  category: counting
  description: The hand is raised with the palm to the listener and a single index finger held up.
  meaning: The number one, the first item, only one.
  examples:
  - There is only one rule here.
  - First, we need a plan.
  - I asked for one thing.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/counting.yaml#count_one}
  - {name: left, authored: motions/counting.yaml#count_one, mirror: true}
- id: count_two
  label: COUNT TWO
  category: counting
  description: The raised hand holds up the index and middle fingers, palm to the listener.
  meaning: The number two, the second item, a pair.
  examples:
  - I have two questions for you.
  - Second, the costs went down.
  - Both of them came, the two of them.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/counting.yaml#count_two}
  - {name: left, authored: motions/counting.yaml#count_two, mirror: true}
- id: count_three
  label: COUNT THREE
  category: counting
  description: 'The raised hand holds up three fingers: index, middle and ring.'
  meaning: The number three, the third item.
  examples:
  - It took three years to build.
  - Third, and most important, we listened.
  - Give me three good reasons.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/counting.yaml#count_three}
  - {name: left, authored: motions/counting.yaml#count_three, mirror: true}
- id: count_four
  label: COUNT FOUR
  category: counting
  description: The raised hand holds up four straight fingers with the thumb folded in.
  meaning: The number four, the fourth item.
  examples:
  - We met four times last month.
  - Fourth on the list is the budget.
  - There are four of us in the team.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/counting.yaml#count_four}
  - {name: left, authored: motions/counting.yaml#count_four, mirror: true}
- id: count_five
  label: COUNT FIVE
  category: counting
  description: The raised hand opens fully, all five fingers spread, palm to the listener.
  meaning: The number five, a handful, the fifth item.
  examples:
  - Give me five minutes.
  - Five people signed up.
  - And fifth, we celebrate.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/counting.yaml#count_five}
  - {name: left, authored: motions/counting.yaml#count_five, mirror: true}
- id: thumbs_up
  label: THUMBS UP
  category: emblem
  description: A fist held out in front with the thumb sticking straight up.
  meaning: 'Approval and agreement: good, well done, all fine.'
  examples:
  - Great job, that was excellent.
  - Everything is fine here.
  - Yes, I like that idea a lot.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/emblems.yaml#thumbs_up}
  - {name: left, authored: motions/emblems.yaml#thumbs_up, mirror: true}
- id: thumbs_down
  label: THUMBS DOWN
  category: emblem
  description: A fist held out in front with the thumb turned to point at the floor.
  meaning: 'Disapproval and rejection: bad, no good, it failed.'
  examples:
  - The movie was terrible.
  - They voted the proposal down.
  - That is not good enough.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/emblems.yaml#thumbs_down}
  - {name: left, authored: motions/emblems.yaml#thumbs_down, mirror: true}
- id: ok_ring
  label: OK RING
  category: emblem
  description: Thumb and index tips touch to form a ring while the other fingers stand up.
  meaning: Everything is okay, agreed, perfect.
  examples:
  - Okay, we have a deal.
  - The result was just perfect.
  - Sure, that works for me.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/emblems.yaml#ok_ring}
  - {name: left, authored: motions/emblems.yaml#ok_ring, mirror: true}
- id: v_sign
  label: V SIGN
  category: emblem
  description: Index and middle fingers raised in a V with the palm facing out.
  meaning: Victory or peace, a happy greeting.
  examples:
  - We won the match!
  - Peace to all of you.
  - Victory is ours at last.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/emblems.yaml#v_sign}
  - {name: left, authored: motions/emblems.yaml#v_sign, mirror: true}
- id: wave_hello
  label: WAVE HELLO
  category: emblem
  description: The open hand is raised beside the head and rocks side to side, palm out.
  meaning: 'Greeting or farewell: hello, hi, goodbye.'
  examples:
  - Hi everyone, good to see you.
  - Say goodbye to the guests.
  - Hello there, over here!
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/emblems.yaml#wave_hello}
  - {name: left, authored: motions/emblems.yaml#wave_hello, mirror: true}
- id: stop_palm
  label: STOP
  category: emblem
  description: The flat hand pushes forward with the palm out and fingers up.
  meaning: Stop, halt, wait, do not go further.
  examples:
  - Stop right there.
  - Hold on, wait a second.
  - We have to halt this now.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/emblems.yaml#stop_palm}
  - {name: left, authored: motions/emblems.yaml#stop_palm, mirror: true}
- id: shush
  label: SHUSH
  category: emblem
  description: The index finger is held upright against the lips; the head bows a little.
  meaning: Be quiet, keep it secret.
  examples:
  - Quiet, the baby is sleeping.
  - Keep this a secret between us.
  - Please, not a word about it.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/emblems.yaml#shush}
  - {name: left, authored: motions/emblems.yaml#shush, mirror: true}
- id: fingers_crossed
  label: FINGERS CROSSED
  category: emblem
  description: The raised hand crosses the middle finger over the index.
  meaning: Hoping for luck, wishing something goes well.
  examples:
  - Let us hope it works out.
  - Fingers crossed for the exam.
  - I really hope we get lucky.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/emblems.yaml#fingers_crossed}
  - {name: left, authored: motions/emblems.yaml#fingers_crossed, mirror: true}
- id: call_me
  label: CALL ME
  category: emblem
  description: Thumb and little finger spread like a telephone held to the ear.
  meaning: 'Phoning: call me, I will ring you, on the phone.'
  examples:
  - Call me when you get home.
  - I was on the phone all day.
  - Give them a ring tomorrow.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/emblems.yaml#call_me}
  - {name: left, authored: motions/emblems.yaml#call_me, mirror: true}
- id: finger_wag
  label: FINGER WAG
  category: emblem
  description: The upright index finger wags from side to side, often with a small head shake.
  meaning: 'A warning or a refusal: no, don''t, not allowed.'
  examples:
  - No, no, you cannot do that.
  - Don't even think about it.
  - That is not allowed here.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/emblems.yaml#finger_wag}
  - {name: left, authored: motions/emblems.yaml#finger_wag, mirror: true}
- id: beckon_finger
  label: BECKON WITH A FINGER
  category: emblem
  description: The palm faces up and the index finger curls in and out towards the speaker.
  meaning: Come closer, come over here.
  examples:
  - Come here, I want to show you something.
  - Step closer, please.
  - Hey you, come over.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/emblems.yaml#beckon_finger}
  - {name: left, authored: motions/emblems.yaml#beckon_finger, mirror: true}
- id: money
  label: MONEY FINGERS
  category: emblem
  description: The thumb rubs against the curled fingertips, palm up.
  meaning: Money, cost, payment.
  examples:
  - It costs a lot of money.
  - They want to get paid first.
  - Where is all the cash going?
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/emblems.yaml#money}
  - {name: left, authored: motions/emblems.yaml#money, mirror: true}
- id: salute
  label: SALUTE
  category: emblem
  description: The flat hand rises to the brow, fingers to the temple, then holds.
  meaning: Respect, acknowledgement, yes sir, at your service.
  examples:
  - Yes sir, right away.
  - I salute your courage.
  - Message received, captain.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/emblems.yaml#salute}
  - {name: right-slow, authored: motions/emblems.yaml#salute, tempo: 0.8}
- id: present_idea
  label: PRESENT AN IDEA
  category: metaphoric
  description: One open hand, palm up, moves forward and out as if offering something on it.
  meaning: Putting forward an idea or a point for the listener to consider.
  examples:
  - Here is what I propose.
  - Consider this possibility.
  - My suggestion is simple.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/metaphoric.yaml#present_idea}
  - {name: left, authored: motions/metaphoric.yaml#present_idea, mirror: true}
- id: present_both
  label: OFFER WITH BOTH HANDS
  category: metaphoric
  description: Both open hands, palms up, move forward together as if holding something out.
  meaning: Presenting something openly, this is it, here you are.
  examples:
  - So this is our new product.
  - Here it is, all of it.
  - That is the whole story.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/metaphoric.yaml#present_both}
  - {name: subtle, authored: motions/metaphoric.yaml#present_both, amplitude: 0.75, tempo: 1.2}
- id: weigh_options
  label: WEIGH TWO OPTIONS
  category: metaphoric
  description: Both cupped hands, palms up, bob up and down in turn like the pans of a scale.
  meaning: Comparing two alternatives, on one hand and on the other.
  examples:
  - We could stay, or we could leave.
  - On one hand it is cheap, on the other it is slow.
  - I am torn between the two.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/metaphoric.yaml#weigh_options}
  - {name: subtle, authored: motions/metaphoric.yaml#weigh_options, amplitude: 0.75, tempo: 1.2}
- id: big
  label: BIG
  category: metaphoric
  description: Both hands spread wide apart facing each other, fingers curved.
  meaning: 'Large size or importance: huge, enormous, a big deal.'
  examples:
  - It was a huge building.
  - This is a big opportunity.
  - The crowd was enormous.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/metaphoric.yaml#big}
  - {name: subtle, authored: motions/metaphoric.yaml#big, amplitude: 0.75, tempo: 1.2}
- id: small
  label: SMALL
  category: metaphoric
  description: Thumb and index close to a tiny gap in front of the face.
  meaning: 'Very little: tiny, a small amount, just a bit.'
  examples:
  - Just a tiny bit of salt.
  - The difference is very small.
  - It was a little mistake.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/metaphoric.yaml#small}
  - {name: left, authored: motions/metaphoric.yaml#small, mirror: true}
- id: growth
  label: GROWTH
  category: metaphoric
  description: Both hands rise and open from low in front to high and apart.
  meaning: 'Increase and development: it grew, expanding, getting bigger.'
  examples:
  - The company grew very fast.
  - Our community keeps expanding.
  - Watch the idea grow over time.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/metaphoric.yaml#growth}
  - {name: subtle, authored: motions/metaphoric.yaml#growth, amplitude: 0.75, tempo: 1.2}
- id: cut_off
  label: CUT OFF
  category: metaphoric
  description: The flat hand, palm down, slices sharply sideways through the air.
  meaning: 'Ending something abruptly: stop it, cut it out, that''s final.'
  examples:
  - We cut off all contact.
  - That discussion is over.
  - They ended the project right there.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/metaphoric.yaml#cut_off}
  - {name: left, authored: motions/metaphoric.yaml#cut_off, mirror: true}
- id: wipe_away
  label: WIPE AWAY
  category: metaphoric
  description: The flat palm sweeps across and out as if clearing a table.
  meaning: 'Dismissing or removing: forget it, clear it all away.'
  examples:
  - Forget about the old plan.
  - Let us clear all that away.
  - Those worries are gone now.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/metaphoric.yaml#wipe_away}
  - {name: left, authored: motions/metaphoric.yaml#wipe_away, mirror: true}
- id: together
  label: TOGETHER
  category: metaphoric
  description: Both flat hands come in from the sides until they meet in front of the body.
  meaning: Joining, unity, bringing things together.
  examples:
  - We have to work together.
  - The two teams merged.
  - Bring all the pieces together.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/metaphoric.yaml#together}
  - {name: quick, authored: motions/metaphoric.yaml#together, tempo: 1.25}
- id: apart
  label: APART
  category: metaphoric
  description: Both flat hands start together in the middle and separate to the sides.
  meaning: 'Separation or division: split up, drifting apart.'
  examples:
  - They split up last year.
  - The group fell apart.
  - Keep these two things separate.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/metaphoric.yaml#apart}
  - {name: subtle, authored: motions/metaphoric.yaml#apart, amplitude: 0.75, tempo: 1.2}
- id: precise
  label: PRECISE PINCH
  category: metaphoric
  description: The thumb and index close into a pinch that makes a small exact jab forward.
  meaning: 'Precision and exactness: exactly this, a fine detail.'
  examples:
  - It has to be exactly right.
  - Pay attention to this one detail.
  - The timing was precise.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/metaphoric.yaml#precise}
  - {name: left, authored: motions/metaphoric.yaml#precise, mirror: true}
- id: give
  label: GIVE
  category: metaphoric
  description: A cupped palm-up hand moves from the chest out towards the listener.
  meaning: Giving or offering something to someone.
  examples:
  - I want to give you this chance.
  - We offer our help.
  - Take it, it is yours.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/metaphoric.yaml#give}
  - {name: left, authored: motions/metaphoric.yaml#give, mirror: true}
- id: grab
  label: GRAB
  category: metaphoric
  description: An open clawed hand reaches forward and closes into a fist pulling back.
  meaning: Seizing, getting hold of something, taking the chance.
  examples:
  - Grab the opportunity while you can.
  - She took control of the company.
  - We caught it just in time.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/metaphoric.yaml#grab}
  - {name: left, authored: motions/metaphoric.yaml#grab, mirror: true}
- id: push_away
  label: PUSH AWAY
  category: metaphoric
  description: Both flat palms push forward away from the body.
  meaning: Rejecting or keeping at a distance.
  examples:
  - I pushed the idea away.
  - Keep them out of this.
  - We refuse to accept that.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/metaphoric.yaml#push_away}
  - {name: subtle, authored: motions/metaphoric.yaml#push_away, amplitude: 0.75, tempo: 1.2}
- id: connect
  label: CONNECT
  category: metaphoric
  description: Both index fingers move towards each other until their tips meet.
  meaning: A link or relation between two things.
  examples:
  - These two events are connected.
  - We linked the systems.
  - There is a direct relation here.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/metaphoric.yaml#connect}
  - {name: quick, authored: motions/metaphoric.yaml#connect, tempo: 1.25}
- id: step_by_step
  label: STEP BY STEP
  category: metaphoric
  description: The flat hand, edge down, chops in small steps moving outwards.
  meaning: 'A gradual sequence: one step at a time, progressively.'
  examples:
  - We do it step by step.
  - First this, then that, then the next.
  - Slowly, one stage at a time.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/metaphoric.yaml#step_by_step}
  - {name: left, authored: motions/metaphoric.yaml#step_by_step, mirror: true}
- id: cycle
  label: CYCLE
  category: metaphoric
  description: The index finger draws a circle in front of the body.
  meaning: 'Repetition and cycles: over and over, around again.'
  examples:
  - It happens again and again.
  - The seasons come around.
  - We are going in circles.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/metaphoric.yaml#cycle}
  - {name: left, authored: motions/metaphoric.yaml#cycle, mirror: true}
- id: everything
  label: EVERYTHING
  category: metaphoric
  description: Both flat hands, palms down, sweep out wide from the centre.
  meaning: 'Totality: everything, all of it, the whole world.'
  examples:
  - We lost everything.
  - All of it has to change.
  - The whole world is watching.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/metaphoric.yaml#everything}
  - {name: subtle, authored: motions/metaphoric.yaml#everything, amplitude: 0.75, tempo: 1.2}
- id: enough
  label: ENOUGH
  category: metaphoric
  description: The hands cross in front, palms down, and snap apart to the sides.
  meaning: 'Finality: that''s enough, finished, no more.'
  examples:
  - Enough, I have heard it all.
  - That's it, we are done.
  - No more excuses.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/metaphoric.yaml#enough}
  - {name: subtle, authored: motions/metaphoric.yaml#enough, amplitude: 0.75, tempo: 1.2}
- id: more
  label: MORE
  category: metaphoric
  description: A flat palm-down hand climbs upwards in steps.
  meaning: 'Increasing amounts: more and more, higher and higher.'
  examples:
  - It gets better and better.
  - Prices keep going up.
  - We need more and more space.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/metaphoric.yaml#more}
  - {name: left, authored: motions/metaphoric.yaml#more, mirror: true}
- id: less
  label: LESS
  category: metaphoric
  description: A flat palm-down hand steps downwards.
  meaning: 'Decreasing amounts: less and less, going down.'
  examples:
  - Sales dropped month after month.
  - We use less energy now.
  - Fewer people come every year.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/metaphoric.yaml#less}
  - {name: left, authored: motions/metaphoric.yaml#less, mirror: true}
- id: outline_box
  label: OUTLINE A BOX
  category: iconic
  description: Both index fingers trace the top, sides and bottom of a square in the air.
  meaning: A box, a frame, a square or a container.
  examples:
  - It came in a big square box.
  - Think inside this frame.
  - The screen was about this size.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/iconic.yaml#outline_box}
  - {name: subtle, authored: motions/iconic.yaml#outline_box, amplitude: 0.75, tempo: 1.2}
- id: ball
  label: HOLD A BALL
  category: iconic
  description: Both curved hands face each other as if holding a round object and turn it slightly.
  meaning: A round object, a sphere, or a whole thing held together.
  examples:
  - It was round like a ball.
  - Imagine the whole planet.
  - Hold the idea as one piece.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/iconic.yaml#ball}
  - {name: subtle, authored: motions/iconic.yaml#ball, amplitude: 0.75, tempo: 1.2}
- id: line
  label: DRAW A LINE
  category: iconic
  description: The index finger traces a straight horizontal line across in front of the body.
  meaning: A line, a path, a timeline or a limit.
  examples:
  - Draw a line under the past.
  - The road goes straight on.
  - Along this timeline we see it.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/iconic.yaml#line}
  - {name: left, authored: motions/iconic.yaml#line, mirror: true}
- id: rising
  label: RISING
  category: iconic
  description: The flat palm-up hand rises from low to high; the gaze follows.
  meaning: 'Something going up: rising, climbing, taking off.'
  examples:
  - The sun rose over the hills.
  - Demand is rising fast.
  - The plane climbed into the sky.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/iconic.yaml#rising}
  - {name: left, authored: motions/iconic.yaml#rising, mirror: true}
- id: falling
  label: FALLING
  category: iconic
  description: The flat palm-down hand sinks from high to low.
  meaning: 'Something going down: falling, dropping, collapsing.'
  examples:
  - The stock price fell sharply.
  - Rain kept falling all day.
  - The tower came down.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/iconic.yaml#falling}
  - {name: left, authored: motions/iconic.yaml#falling, mirror: true}
- id: tall
  label: TALL
  category: iconic
  description: The flat palm-down hand is raised high to the side, marking a height.
  meaning: 'Great height: tall, high up, this tall.'
  examples:
  - He is really tall.
  - The wall was higher than me.
  - The plant grew this high.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/iconic.yaml#tall}
  - {name: left, authored: motions/iconic.yaml#tall, mirror: true}
- id: short
  label: SHORT
  category: iconic
  description: The flat palm-down hand is held low beside the body, marking a small height.
  meaning: 'Small height: short, a child, this low.'
  examples:
  - When I was a little kid.
  - The dog is only this high.
  - The fence is quite low.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/iconic.yaml#short}
  - {name: left, authored: motions/iconic.yaml#short, mirror: true}
- id: long
  label: LONG
  category: iconic
  description: Both pinching hands start together and draw apart sideways, stretching something.
  meaning: 'Length or duration: long, stretched out, a long time.'
  examples:
  - It was a very long road.
  - The meeting went on forever.
  - Stretch it out a bit more.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/iconic.yaml#long}
  - {name: subtle, authored: motions/iconic.yaml#long, amplitude: 0.75, tempo: 1.2}
- id: outline_circle
  label: OUTLINE A CIRCLE
  category: iconic
  description: Both index fingers start at the top and trace the two halves of a circle down to the
    bottom.
  meaning: A circle, a round shape, a group or a whole.
  examples:
  - We sat in a circle.
  - It is a round table.
  - The whole group is included.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/iconic.yaml#outline_circle}
  - {name: subtle, authored: motions/iconic.yaml#outline_circle, amplitude: 0.75, tempo: 1.2}
- id: ups_and_downs
  label: UPS AND DOWNS
  category: iconic
  description: A flat hand moves sideways along a wavy path, rising and dipping.
  meaning: 'Fluctuation: ups and downs, a bumpy ride, waves.'
  examples:
  - Life has its ups and downs.
  - The market was very bumpy.
  - The waves rolled in.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/iconic.yaml#ups_and_downs}
  - {name: left, authored: motions/iconic.yaml#ups_and_downs, mirror: true}
- id: wall
  label: WALL
  category: iconic
  description: Both flat hands stand upright, palms forward, side by side like a barrier.
  meaning: 'A barrier or obstacle: a wall, blocked, no way through.'
  examples:
  - We hit a wall.
  - There is a barrier between us.
  - They blocked every way out.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/iconic.yaml#wall}
  - {name: subtle, authored: motions/iconic.yaml#wall, amplitude: 0.75, tempo: 1.2}
- id: far_away
  label: FAR AWAY
  category: iconic
  description: The hand stretches far forward and up, opening towards the distance.
  meaning: Great distance in space or time.
  examples:
  - They live far away.
  - That is years in the future.
  - It is a long way from here.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/iconic.yaml#far_away}
  - {name: left, authored: motions/iconic.yaml#far_away, mirror: true}
- id: shrug
  label: SHRUG
  category: affect
  description: Both shoulders rise, the open palms turn up and out, the head tilts.
  meaning: 'Not knowing or not caring: I don''t know, who knows, whatever.'
  examples:
  - I have no idea where he went.
  - Who knows what will happen.
  - Whatever, it does not matter.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/affect.yaml#shrug}
  - {name: subtle, authored: motions/affect.yaml#shrug, amplitude: 0.75, tempo: 1.2}
- id: facepalm
  label: FACEPALM
  category: affect
  description: The flat hand covers the forehead and face while the head drops into it.
  meaning: Embarrassment or exasperation at a mistake.
  examples:
  - I can't believe I forgot again.
  - What a stupid mistake.
  - Oh no, not this again.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/affect.yaml#facepalm}
  - {name: left, authored: motions/affect.yaml#facepalm, mirror: true}
- id: hand_on_heart
  label: HAND ON HEART
  category: affect
  description: The right hand lays flat on the left side of the chest, head tilting slightly.
  meaning: 'Sincerity and deep feeling: honestly, from the heart, I mean it.'
  examples:
  - I truly mean it.
  - From the bottom of my heart, thank you.
  - Honestly, I did my best.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/affect.yaml#hand_on_heart}
  - {name: right-slow, authored: motions/affect.yaml#hand_on_heart, tempo: 0.8}
- id: fist_pump
  label: FIST PUMP
  category: affect
  description: A fist raised near the shoulder is pulled down sharply.
  meaning: 'Triumph and excitement: yes, we did it.'
  examples:
  - Yes! We finally did it.
  - We won the final.
  - That worked out perfectly.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/affect.yaml#fist_pump}
  - {name: left, authored: motions/affect.yaml#fist_pump, mirror: true}
- id: applause
  label: APPLAUSE
  category: affect
  description: Both flat hands clap together repeatedly in front of the chest.
  meaning: Praise and congratulations, well done.
  examples:
  - Let's give them a big hand.
  - Congratulations to the winners.
  - That was a brilliant show.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/affect.yaml#applause}
  - {name: quick, authored: motions/affect.yaml#applause, tempo: 1.25}
- id: head_scratch
  label: SCRATCH THE HEAD
  category: affect
  description: The fingers scratch the side of the head while it tilts.
  meaning: 'Puzzlement: confused, I wonder, that''s odd.'
  examples:
  - I am really confused by this.
  - Hmm, how did that happen?
  - I could not figure it out.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/affect.yaml#head_scratch}
  - {name: left, authored: motions/affect.yaml#head_scratch, mirror: true}
- id: hands_up
  label: HANDS UP
  category: affect
  description: Both open hands rise to head height with palms to the front, leaning back a little.
  meaning: 'Surrender or innocence: I give up, it wasn''t me.'
  examples:
  - Okay, I give up.
  - It wasn't me, I swear.
  - Don't look at me.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/affect.yaml#hands_up}
  - {name: subtle, authored: motions/affect.yaml#hands_up, amplitude: 0.75, tempo: 1.2}
- id: cheer
  label: CHEER
  category: affect
  description: Both fists shoot up high above the head.
  meaning: Celebration and victory.
  examples:
  - We are the champions!
  - Hooray, it is the weekend.
  - We made it to the top.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/affect.yaml#cheer}
  - {name: subtle, authored: motions/affect.yaml#cheer, amplitude: 0.75, tempo: 1.2}
- id: rub_hands
  label: RUB HANDS
  category: affect
  description: The palms press together and rub back and forth in front of the body.
  meaning: Eager anticipation, getting ready to start.
  examples:
  - I can't wait to get started.
  - This is going to be fun.
  - Let's see what we have here.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/affect.yaml#rub_hands}
  - {name: quick, authored: motions/affect.yaml#rub_hands, tempo: 1.25}
- id: pray_please
  label: PLEASE
  category: affect
  description: The palms press together, fingers up, in front of the chest, with a small bow.
  meaning: 'Pleading, thanks or a hope: please, I beg you, thank you.'
  examples:
  - Please, just this once.
  - I really hope it works.
  - Thank you so much.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/affect.yaml#pray_please}
  - {name: quick, authored: motions/affect.yaml#pray_please, tempo: 1.25}
- id: thinking_chin
  label: THINKING
  category: affect
  description: A loose fist rests at the chin while the head tilts and looks up.
  meaning: Pondering and considering.
  examples:
  - Let me think about it.
  - I wonder if that is true.
  - Hmm, that is a good question.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/affect.yaml#thinking_chin}
  - {name: left, authored: motions/affect.yaml#thinking_chin, mirror: true}
- id: wipe_brow
  label: WIPE THE BROW
  category: affect
  description: The back of the hand wipes across the forehead and drops away.
  meaning: 'Relief after effort or danger: phew, that was close.'
  examples:
  - Phew, that was close.
  - Finally, it is all over.
  - What a hard day's work.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/affect.yaml#wipe_brow}
  - {name: left, authored: motions/affect.yaml#wipe_brow, mirror: true}
- id: cover_mouth
  label: COVER THE MOUTH
  category: affect
  description: The flat hand jumps up to cover the mouth as the body pulls back.
  meaning: 'Surprise or shock, or having said too much: oops, oh my.'
  examples:
  - Oh my god, really?
  - Oops, I shouldn't have said that.
  - I was shocked by the news.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/affect.yaml#cover_mouth}
  - {name: left, authored: motions/affect.yaml#cover_mouth, mirror: true}
- id: fist_shake
  label: SHAKE THE FIST
  category: affect
  description: A clenched fist shakes in small hard strokes in front of the body.
  meaning: Anger, frustration or fierce determination.
  examples:
  - I was so angry with them.
  - We will fight for this.
  - That makes me furious.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/affect.yaml#fist_shake}
  - {name: left, authored: motions/affect.yaml#fist_shake, mirror: true}
- id: beat_emphasis
  label: EMPHASIS BEAT
  category: discourse
  description: A relaxed hand, palm down, strikes down twice in time with stressed words.
  meaning: 'Marks the important words: this matters, listen.'
  examples:
  - This is really, really important.
  - We must act now.
  - I said no, and I mean no.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/discourse.yaml#beat_emphasis}
  - {name: left, authored: motions/discourse.yaml#beat_emphasis, mirror: true}
- id: beat_both
  label: TWO-HAND BEAT
  category: discourse
  description: Both hands, palms facing each other, beat down together twice.
  meaning: Strong emphasis on a key statement.
  examples:
  - Every single one of us counts.
  - This is the moment to change.
  - We need real results.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/discourse.yaml#beat_both}
  - {name: subtle, authored: motions/discourse.yaml#beat_both, amplitude: 0.75, tempo: 1.2}
- id: list_first
  label: LIST THE FIRST POINT
  category: discourse
  description: One hand is held up with fingers spread; the other index touches its index finger.
  meaning: Introducing the first item of a list.
  examples:
  - First of all, thank you for coming.
  - The first point is safety.
  - To begin with, look at the costs.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/discourse.yaml#list_first}
  - {name: mirrored, authored: motions/discourse.yaml#list_first, mirror: true}
  - {name: quick, authored: motions/discourse.yaml#list_first, tempo: 1.25}
- id: list_second
  label: LIST THE SECOND POINT
  category: discourse
  description: One hand is held up with fingers spread; the other index touches its middle finger.
  meaning: Introducing the second item of a list.
  examples:
  - Second, we need more time.
  - The next point is quality.
  - Then there is the question of money.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/discourse.yaml#list_second}
  - {name: mirrored, authored: motions/discourse.yaml#list_second, mirror: true}
  - {name: quick, authored: motions/discourse.yaml#list_second, tempo: 1.25}
- id: list_third
  label: LIST THE THIRD POINT
  category: discourse
  description: One hand is held up with fingers spread; the other index touches its ring finger.
  meaning: Introducing the third item of a list.
  examples:
  - Third, and finally, the timeline.
  - The last point is training.
  - And thirdly, we celebrate.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/discourse.yaml#list_third}
  - {name: mirrored, authored: motions/discourse.yaml#list_third, mirror: true}
  - {name: quick, authored: motions/discourse.yaml#list_third, tempo: 1.25}
- id: ring_beat
  label: PRECISION BEAT
  category: discourse
  description: A ring of thumb and index beats down twice, marking a precise point.
  meaning: 'Making a precise point: exactly this, specifically.'
  examples:
  - Specifically, I mean this part.
  - The key word here is trust.
  - That is precisely the point.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/discourse.yaml#ring_beat}
  - {name: left, authored: motions/discourse.yaml#ring_beat, mirror: true}
- id: and_so_on
  label: AND SO ON
  category: discourse
  description: A relaxed hand rolls forward in loops moving outwards.
  meaning: 'Continuation: and so on, et cetera, it keeps going.'
  examples:
  - Apples, pears, and so on.
  - It went on and on.
  - Emails, calls, meetings, you name it.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/discourse.yaml#and_so_on}
  - {name: left, authored: motions/discourse.yaml#and_so_on, mirror: true}
- id: however
  label: ON THE OTHER HAND
  category: discourse
  description: The hand turns over from palm down to palm up while moving aside.
  meaning: 'Contrast: however, but, on the other hand.'
  examples:
  - But there is another side to it.
  - However, it was not that simple.
  - On the other hand, it is cheap.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/discourse.yaml#however}
  - {name: left, authored: motions/discourse.yaml#however, mirror: true}
- id: explain
  label: LET ME EXPLAIN
  category: discourse
  description: Both open hands, palms up and in, move out and forward.
  meaning: Opening an explanation, laying things out.
  examples:
  - Let me explain how it works.
  - Here is the thing.
  - Let me walk you through it.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/discourse.yaml#explain}
  - {name: subtle, authored: motions/discourse.yaml#explain, amplitude: 0.75, tempo: 1.2}
- id: exactly
  label: EXACTLY
  category: discourse
  description: The index finger jabs forward twice at the listener.
  meaning: 'Strong agreement: exactly, that''s right, you got it.'
  examples:
  - Exactly, that is what I meant.
  - You got it.
  - Right, precisely that.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/discourse.yaml#exactly}
  - {name: left, authored: motions/discourse.yaml#exactly, mirror: true}
- id: one_moment
  label: ONE MOMENT
  category: discourse
  description: The index finger is raised and held beside the shoulder.
  meaning: 'Asking for a pause: wait a moment, hold on.'
  examples:
  - Wait a moment, please.
  - Hold on, I need to check.
  - Just one second.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/discourse.yaml#one_moment}
  - {name: left, authored: motions/discourse.yaml#one_moment, mirror: true}
- id: idea
  label: I HAVE AN IDEA
  category: discourse
  description: The index finger shoots up beside the head and the head lifts.
  meaning: 'A sudden idea or insight: I''ve got it.'
  examples:
  - I've got an idea!
  - Suddenly it came to me.
  - Wait, I know what to do.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/discourse.yaml#idea}
  - {name: left, authored: motions/discourse.yaml#idea, mirror: true}
- id: what_question
  label: WHAT?
  category: discourse
  description: One open palm turns up and bounces once while the head tilts.
  meaning: 'A question or disbelief: what, why, how come.'
  examples:
  - What are you talking about?
  - Why would anyone do that?
  - So what is the plan?
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/discourse.yaml#what_question}
  - {name: left, authored: motions/discourse.yaml#what_question, mirror: true}
- id: no_headshake
  label: 'NO'
  category: everyday
  description: The head shakes from side to side while a raised flat hand sways.
  meaning: 'Negation and refusal: no, not at all.'
  examples:
  - No, that is not true.
  - Not at all, I disagree.
  - No way, I won't do it.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/everyday.yaml#no_headshake}
  - {name: left, authored: motions/everyday.yaml#no_headshake, mirror: true}
- id: yes_nod
  label: 'YES'
  category: everyday
  description: The head nods down twice while the hand beats lightly.
  meaning: 'Agreement: yes, right, I agree.'
  examples:
  - Yes, absolutely.
  - Right, I agree with you.
  - Sure, let's do it.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/everyday.yaml#yes_nod}
  - {name: left, authored: motions/everyday.yaml#yes_nod, mirror: true}
- id: come_here
  label: COME HERE
  category: everyday
  description: The palm-up hand scoops the fingers in towards the body repeatedly.
  meaning: Calling someone over, inviting them closer.
  examples:
  - Come on over here.
  - Join us, come closer.
  - Bring it over here.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/everyday.yaml#come_here}
  - {name: left, authored: motions/everyday.yaml#come_here, mirror: true}
- id: calm_down
  label: CALM DOWN
  category: everyday
  description: Both palms face down and press gently down twice.
  meaning: 'Calming: take it easy, slow down, relax.'
  examples:
  - Calm down, it is fine.
  - Let's all take it easy.
  - Slow down a little.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/everyday.yaml#calm_down}
  - {name: subtle, authored: motions/everyday.yaml#calm_down, amplitude: 0.75, tempo: 1.2}
- id: so_so
  label: SO-SO
  category: everyday
  description: An open palm-down hand rocks from side to side.
  meaning: 'Something mediocre or uncertain: so-so, more or less.'
  examples:
  - It was okay, so-so.
  - More or less, I suppose.
  - Maybe, maybe not.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/everyday.yaml#so_so}
  - {name: left, authored: motions/everyday.yaml#so_so, mirror: true}
- id: all_of_you
  label: ALL OF YOU
  category: everyday
  description: A palm-up hand sweeps across from the centre out, including everybody.
  meaning: 'The whole audience: all of you, everyone here.'
  examples:
  - Thank you all for coming.
  - Everyone here can help.
  - This is for all of you.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/everyday.yaml#all_of_you}
  - {name: left, authored: motions/everyday.yaml#all_of_you, mirror: true}
- id: me_myself
  label: ME MYSELF
  category: everyday
  description: Both flat hands come to rest on the chest.
  meaning: 'Emphasising oneself: me, myself, personally.'
  examples:
  - I myself saw it happen.
  - Personally, I love it.
  - It touched me deeply.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/everyday.yaml#me_myself}
  - {name: quick, authored: motions/everyday.yaml#me_myself, tempo: 1.25}
- id: go_away
  label: GO AWAY
  category: everyday
  description: The back of the hand flicks outwards, shooing something off.
  meaning: 'Dismissal: go away, get lost, never mind.'
  examples:
  - Go away, leave me alone.
  - Never mind, forget it.
  - Off you go now.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/everyday.yaml#go_away}
  - {name: left, authored: motions/everyday.yaml#go_away, mirror: true}
- id: watch_tap
  label: TAP THE WATCH
  category: everyday
  description: The index finger taps the wrist of the other arm held across the body.
  meaning: 'Time and lateness: hurry up, it''s late, time''s running out.'
  examples:
  - We are running out of time.
  - You are late again.
  - What time is it?
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/everyday.yaml#watch_tap}
  - {name: mirrored, authored: motions/everyday.yaml#watch_tap, mirror: true}
  - {name: quick, authored: motions/everyday.yaml#watch_tap, tempo: 1.25}
- id: cup_ear
  label: CUP THE EAR
  category: everyday
  description: A cupped hand is held behind the ear as the head turns to listen.
  meaning: 'Listening or not hearing: I can''t hear you, listen.'
  examples:
  - Sorry, I can't hear you.
  - Listen carefully.
  - Speak up, please.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/everyday.yaml#cup_ear}
  - {name: left, authored: motions/everyday.yaml#cup_ear, mirror: true}
- id: crazy
  label: CRAZY
  category: everyday
  description: The index finger circles beside the temple.
  meaning: 'Madness or nonsense: crazy, out of his mind.'
  examples:
  - That plan is completely crazy.
  - He must be out of his mind.
  - It drove me mad.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/everyday.yaml#crazy}
  - {name: left, authored: motions/everyday.yaml#crazy, mirror: true}
- id: hurry
  label: HURRY
  category: everyday
  description: Both hands roll over each other quickly in front of the body.
  meaning: 'Speed and urgency: hurry, quickly, keep going.'
  examples:
  - Hurry up, we are late.
  - Come on, faster.
  - Let's get this moving.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/everyday.yaml#hurry}
  - {name: subtle, authored: motions/everyday.yaml#hurry, amplitude: 0.75, tempo: 1.2}
- id: sleep
  label: SLEEP
  category: everyday
  description: The palms press together beside the cheek and the head rests on them.
  meaning: Sleep and tiredness.
  examples:
  - I am so tired, I need to sleep.
  - The kids are in bed already.
  - I slept ten hours.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/everyday.yaml#sleep}
  - {name: mirrored, authored: motions/everyday.yaml#sleep, mirror: true}
  - {name: quick, authored: motions/everyday.yaml#sleep, tempo: 1.25}
- id: look
  label: LOOK
  category: everyday
  description: A V of two fingers points at the eyes, then the index points out ahead.
  meaning: Look, watch, pay attention to that.
  examples:
  - Look at that!
  - Watch what happens next.
  - Keep your eyes on the road.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/everyday.yaml#look}
  - {name: left, authored: motions/everyday.yaml#look, mirror: true}
- id: welcome
  label: WELCOME
  category: everyday
  description: Both arms open wide with palms up and forward.
  meaning: Open welcome and inclusion.
  examples:
  - Welcome, everyone!
  - Our doors are open to all.
  - Make yourselves at home.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: both
  clips:
  - {name: full, authored: motions/everyday.yaml#welcome}
  - {name: subtle, authored: motions/everyday.yaml#welcome, amplitude: 0.75, tempo: 1.2}
- id: blah_blah
  label: BLAH BLAH
  category: everyday
  description: The flat hand opens and shuts like a talking mouth.
  meaning: 'Empty talk or chatter: blah blah, talking too much.'
  examples:
  - He talks and talks all day.
  - Blah blah, the same old story.
  - It was all just chatter.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/everyday.yaml#blah_blah}
  - {name: left, authored: motions/everyday.yaml#blah_blah, mirror: true}
- id: hand_raise
  label: RAISE A HAND
  category: everyday
  description: The arm goes straight up above the head with the palm open.
  meaning: 'Volunteering or asking to speak: me, here, I have a question.'
  examples:
  - Who wants to go first? Me!
  - I have a question.
  - Raise your hand if you agree.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/everyday.yaml#hand_raise}
  - {name: left, authored: motions/everyday.yaml#hand_raise, mirror: true}
- id: drink
  label: DRINK
  category: everyday
  description: A cupped hand is raised to the mouth as if holding a glass, head tipping back.
  meaning: Drinking, having a drink.
  examples:
  - Let's grab a drink later.
  - I need a coffee.
  - He drank the whole bottle.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/everyday.yaml#drink}
  - {name: left, authored: motions/everyday.yaml#drink, mirror: true}
- id: count_on_fingers
  label: COUNT UP ON FINGERS
  category: everyday
  description: 'The raised hand adds one finger after another: one, two, three, four.'
  meaning: Counting several items or a growing number.
  examples:
  - One, two, three, four of them came.
  - We tried several times.
  - It took a few attempts.
  source: 'semgest authors: authored keyframes solved by IK (MIT licence, same as semgest)'
  hands: right
  clips:
  - {name: right, authored: motions/everyday.yaml#count_on_fingers}
  - {name: left, authored: motions/everyday.yaml#count_on_fingers, mirror: true}
