; qsrsim: the ball experiment (scenes/ball_basket.toml).  The robot holds the
; ball and must get it into the basket by releasing it while its hand moves
; (a throw).  `on` of the domain stands for "in" for a basket.  `qsrsim run`
; adds (allowed ball basket) to :init when the learnt release state is allowed.
(define (problem release-ball-basket)
  (:domain release)
  (:objects
    ball - movable
    basket - surface)
  (:init
    (holding ball)
    (free ball))
  (:goal (on ball basket)))
