; Test problem for scenes/release.pddl: the die lies in a basket and must be
; put on the table; releasing it back into the basket is also possible.
(define (problem release-die-basket-table)
  (:domain release)
  (:objects die - movable
            basket table - surface)
  (:init (hand-empty) (on die basket))
  (:goal (on die table)))
