; qsrsim: the rock experiment.  The robot holds the rock and must put it on the
; table.  With the domain from `qsrsim operator`, the planner also needs
; (allowed rock table) in :init, which the pipeline adds when the learnt
; release state is allowed.
(define (problem release-rock-table)
  (:domain release)
  (:objects
    rock - movable
    table - surface)
  (:init
    (holding rock)
    (free rock))
  (:goal (on rock table)))
