; qsrsim: a robot hand that holds an object (object1) and releases it over
; another object (object2).  `qsrsim operator` adds the `allowed` precondition
; to the release action, so a planner releases only where the learnt release
; state is allowed (step 4 of the approach).
(define (domain release)
  (:requirements :strips :typing)
  (:types
    movable surface - object)   ; movable: object1 (die, carton, ball); surface: object2 (table, basket)

  (:predicates
    (hand-empty)                        ; the hand holds nothing
    (holding ?o - movable)              ; the hand holds ?o
    (free ?o - movable)                 ; ?o is held but over no surface
    (above ?o - movable ?s - surface)   ; the held ?o is over ?s, ready to release
    (on ?o - movable ?s - surface)      ; ?o rests on ?s
    (allowed ?o - movable ?s - surface)
  )

  ;; Take ?o from the surface it rests on; it stays above that surface.
  (:action pick-up
    :parameters (?o - movable ?s - surface)
    :precondition (and (hand-empty) (on ?o ?s))
    :effect (and (holding ?o) (above ?o ?s)
                 (not (hand-empty)) (not (on ?o ?s))))

  ;; Bring the held ?o from nowhere in particular to above ?s.
  (:action move-above
    :parameters (?o - movable ?s - surface)
    :precondition (and (holding ?o) (free ?o))
    :effect (and (above ?o ?s) (not (free ?o))))

  ;; Take the held ?o away from above ?s.
  (:action move-away
    :parameters (?o - movable ?s - surface)
    :precondition (and (holding ?o) (above ?o ?s))
    :effect (and (free ?o) (not (above ?o ?s))))

  ;; Open the hand: ?o falls onto ?s.  The release state (pose and velocities
  ;; of ?o at the moment of release) is what the learnt `allowed` test judges.
  (:action release
    :parameters (?o - movable ?s - surface)
    :precondition (and (holding ?o) (above ?o ?s) (allowed ?o ?s))
    :effect (and (on ?o ?s) (hand-empty)
                 (not (holding ?o)) (not (above ?o ?s))))
)
