; Test domain for `qsrsim operator`: the shapes a precondition can have.
(define (domain variants)
  (:requirements :strips :typing)
  (:types robot movable surface - object
          die - movable)
  (:constants home - surface)
  (:predicates (holding ?o - movable) (above ?o - movable ?s - surface)
               (on ?o - movable ?s - surface) (hand-empty) (waved ?r - robot))

  (:action release-single            ; one literal
    :parameters (?o - movable ?s - surface)
    :precondition (holding ?o)
    :effect (and (on ?o ?s) (hand-empty) (not (holding ?o))))

  (:action release-empty             ; an empty precondition
    :parameters (?o - movable ?s - surface)
    :precondition ()
    :effect (and (on ?o ?s) (hand-empty) (not (holding ?o))))

  (:action robot-release             ; the robot comes first
    :parameters (?r - robot ?o - die ?s - surface)
    :precondition (and
      (holding ?o)       ; held
      (above ?o ?s)      ; over the surface
    )
    :effect (and (on ?o ?s) (hand-empty) (not (holding ?o))))

  (:action wave                      ; only one parameter
    :parameters (?r - robot)
    :precondition (hand-empty)
    :effect (waved ?r))
)
