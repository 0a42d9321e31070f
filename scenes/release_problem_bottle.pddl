; qsrsim: the bottle scene (scenes/bottle_table.toml).  The robot holds the
; bottle and must stand it on the table.  `qsrsim run` adds
; (allowed bottle table) to :init when the learnt release state is allowed.
(define (problem release-bottle-table)
  (:domain release)
  (:objects
    bottle - movable
    table - surface)
  (:init
    (holding bottle)
    (free bottle))
  (:goal (on bottle table)))
