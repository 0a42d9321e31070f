; qsrsim: the carton experiment (scenes/carton_table.toml).  The robot holds
; the carton and must stand it on the table, which now has other things on
; it.  `qsrsim run` adds (allowed carton table) to :init when the learnt
; release state is allowed.
(define (problem release-carton-table)
  (:domain release)
  (:objects
    carton - movable
    table - surface)
  (:init
    (holding carton)
    (free carton))
  (:goal (on carton table)))
