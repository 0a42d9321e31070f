; qsrsim: the die experiment.  The robot holds the die and must put it on the
; table.  With the domain from `qsrsim operator`, the planner also needs
; (allowed die table) in :init, which the pipeline adds when the learnt
; release state is allowed.
(define (problem release-die-table)
  (:domain release)
  (:objects
    die - movable
    table - surface)
  (:init
    (holding die)
    (free die))
  (:goal (on die table)))
