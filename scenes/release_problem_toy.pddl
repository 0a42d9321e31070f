; qsrsim: the toy experiment.  The robot holds the toy and must put it on the
; table.  With the domain from `qsrsim operator`, the planner also needs
; (allowed toy table) in :init, which the pipeline adds when the learnt
; release state is allowed.
(define (problem release-toy-table)
  (:domain release)
  (:objects
    toy - movable
    table - surface)
  (:init
    (holding toy)
    (free toy))
  (:goal (on toy table)))
