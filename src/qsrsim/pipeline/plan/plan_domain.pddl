; qsrsim plan: the release domain (scenes/release.pddl) with the world the
; releases meet.  A world is the task's world plus the objects placed so
; far (in order, at their rest poses); (allowed ?o ?s ?w) holds where the
; learnt allowed/3 of releasing ?o over ?s in world ?w is allowed (or where
; that pair was not learnt yet: the planner is optimistic about worlds it
; has not met).  `on` stands for "in" for a container, as in release.pddl.
(define (domain plan-release)
  (:requirements :strips :typing)
  (:types movable surface world - object)
  (:predicates
    (hand-empty)                                  ; the hand holds nothing
    (waiting ?o - movable)                        ; ?o waits to be placed
    (holding ?o - movable)                        ; the hand holds ?o
    (above ?o - movable ?s - surface)             ; the held ?o is over ?s
    (target ?o - movable ?s - surface)            ; ?o goes onto (into) ?s
    (on ?o - movable ?s - surface)                ; ?o rests on (in) ?s
    (current ?w - world)                          ; the world is ?w now
    (after ?w - world ?o - movable ?v - world)    ; placing ?o in ?w makes ?v
    (allowed ?o - movable ?s - surface ?w - world) ; learnt: release allowed in ?w
  )
  (:action pick-up
    :parameters (?o - movable)
    :precondition (and (hand-empty) (waiting ?o))
    :effect (and (holding ?o) (not (hand-empty)) (not (waiting ?o))))
  (:action move-above
    :parameters (?o - movable ?s - surface)
    :precondition (and (holding ?o) (target ?o ?s))
    :effect (and (above ?o ?s)))
  (:action release
    :parameters (?o - movable ?s - surface ?w - world ?v - world)
    :precondition (and (holding ?o) (above ?o ?s) (current ?w) (after ?w ?o ?v)
                       (allowed ?o ?s ?w))
    :effect (and (on ?o ?s) (hand-empty) (current ?v)
                 (not (holding ?o)) (not (above ?o ?s)) (not (current ?w))))
)
