; qsrsim plan two_in_bin.toml: worlds w_<digest> are met, u<k> not yet
(define (problem two_in_bin)
  (:domain plan-release)
  (:objects
    ball brick - movable
    bin - surface
    w_f67294ba7882 w_4496fabffd1a u1 u2 u3 - world)
  (:init
    (hand-empty)
    (current w_f67294ba7882)
    (waiting ball)
    (waiting brick)
    (target ball bin)
    (target brick bin)
    (after w_f67294ba7882 ball w_4496fabffd1a)
    (allowed ball bin w_f67294ba7882)
    (after w_f67294ba7882 brick u1)
    (allowed brick bin w_f67294ba7882)
    (after w_4496fabffd1a brick u2)
    (after u1 ball u3)
    (allowed ball bin u1))
  (:goal (and (on ball bin) (on brick bin))))
