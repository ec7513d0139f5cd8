; bt-exec home-service domain.
;
; One action (or a few, split by the kind of target) per verb of the behaviour
; language (docs/behaviour-language.md), plus `go`, which drives the
; base between tables and exists only for repair.  Parameters follow the
; triples: the subject first, then the object, then the hand that does it and
; the table the robot stands at.  Static predicates (graspable, pourable, ...)
; come from an object's category; the problem generator writes them.
;
; Reach: (reachable ?y ?h) says that hand ?h reaches ?y from the robot's table,
; to grasp it or to act at it (carry to, pour into, throw into, set on, ...).
; A geometric check that finds it cannot makes it false for that hand; a held
; object's part then goes on in the other hand (set down, grasped again).
;
; Obstruction: (blocking ?o ?y ?h) says that ?o, standing where it stands now,
; is in the way of hand ?h reaching ?y (to grasp it, or to carry, pour, throw,
; put or set something down at it); lifting ?o clears it.  (blocker ?o)
; marks the objects that blocked something when the problem was made: putting
; one back at its original place (`X locate X`) would block again, so
; locate-back is not offered for them and a repair sets a blocker aside on a
; free spot instead (move to the table, locate on the table): only there, never
; carried to, set on, put or thrown into another object (a bottle in the way of
; a tray would otherwise be set on the tray).  This keeps the
; domain free of conditional effects, which pyperplan cannot take and which
; compile away only at an exponential cost.
(define (domain home)
  (:requirements :strips :typing :negative-preconditions
                 :universal-preconditions)
  (:types
    thing hand - object
    item table - thing)

  (:predicates
    ; robot
    (robot-at ?t - table)
    (hand-free ?h - hand)
    (holding ?h - hand ?x - item)
    (in-hand ?x - item)
    (set-down ?x - item)            ; held, but already standing on something
    (near ?x - item ?y - thing)     ; held ?x has been carried to ?y
    ; objects
    (at ?x - item ?t - table)       ; stands (on something) at table ?t
    (origin ?x - item ?t - table)   ; the table of its original place
    (in ?x - item ?c - item)
    (contains ?y - item ?x - item)  ; ?y holds some of what ?x poured
    (watered ?p - item)
    (toasted ?x - item)
    (running ?a - item)
    (reachable ?x - item ?h - hand)
    (blocking ?o - item ?y - item ?h - hand)
    (blocker ?o - item)
    ; categories (static)
    (graspable ?x - item)
    (pourable ?x - item)
    (sprinkler ?x - item)
    (shaker ?x - item)
    (squeezer ?x - item)
    (receptacle ?x - item)
    (plant ?x - item)
    (appliance ?x - item)
    (box ?x - item)
    (place ?x - item)
    (support ?x - item)
    (destination ?x - item)         ; something one carries things to
    (throwable ?x - item))          ; what a throw takes (core.language: a toy)

  (:action grasp
    :parameters (?x - item ?h - hand ?t - table)
    :precondition (and (graspable ?x) (hand-free ?h) (robot-at ?t) (at ?x ?t)
                       (not (in-hand ?x)) (reachable ?x ?h)
                       (forall (?o - item) (not (blocking ?o ?x ?h))))
    :effect (and (not (hand-free ?h)) (holding ?h ?x) (in-hand ?x)
                 (not (at ?x ?t)) (not (set-down ?x))
                 (forall (?y - item ?g - hand) (not (blocking ?x ?y ?g)))
                 (forall (?c - item) (not (in ?x ?c)))
                 (forall (?z - thing) (not (near ?x ?z)))))

  (:action move-to-item
    :parameters (?x - item ?y - item ?h - hand ?t - table)
    :precondition (and (holding ?h ?x) (not (blocker ?x)) (destination ?y)
                       (robot-at ?t) (at ?y ?t) (reachable ?y ?h)
                       (forall (?o - item) (not (blocking ?o ?y ?h))))
    :effect (and (near ?x ?y) (not (set-down ?x)) (not (at ?x ?t))))

  (:action move-to-table
    :parameters (?x - item ?h - hand ?t - table)
    :precondition (and (holding ?h ?x) (robot-at ?t))
    :effect (and (near ?x ?t) (not (set-down ?x)) (not (at ?x ?t))))

  (:action pour
    :parameters (?x - item ?y - item ?h - hand ?t - table)
    :precondition (and (holding ?h ?x) (pourable ?x) (receptacle ?y)
                       (robot-at ?t) (at ?y ?t) (reachable ?y ?h) (not (in-hand ?y))
                       (forall (?o - item) (not (blocking ?o ?y ?h))))
    :effect (and (contains ?y ?x)))

  (:action water
    :parameters (?x - item ?y - item ?h - hand ?t - table)
    :precondition (and (holding ?h ?x) (sprinkler ?x) (plant ?y)
                       (robot-at ?t) (at ?y ?t) (reachable ?y ?h) (not (in-hand ?y))
                       (forall (?o - item) (not (blocking ?o ?y ?h))))
    :effect (and (watered ?y)))

  (:action sprinkle
    :parameters (?x - item ?y - item ?h - hand ?t - table)
    :precondition (and (holding ?h ?x) (shaker ?x) (receptacle ?y)
                       (robot-at ?t) (at ?y ?t) (reachable ?y ?h) (not (in-hand ?y))
                       (forall (?o - item) (not (blocking ?o ?y ?h))))
    :effect (and (contains ?y ?x)))

  (:action squeeze
    :parameters (?x - item ?y - item ?h - hand ?t - table)
    :precondition (and (holding ?h ?x) (squeezer ?x) (receptacle ?y)
                       (robot-at ?t) (at ?y ?t) (reachable ?y ?h) (not (in-hand ?y))
                       (forall (?o - item) (not (blocking ?o ?y ?h))))
    :effect (and (contains ?y ?x)))

  (:action put
    :parameters (?x - item ?y - item ?h - hand ?t - table)
    :precondition (and (holding ?h ?x) (not (blocker ?x)) (appliance ?y)
                       (robot-at ?t) (at ?y ?t) (reachable ?y ?h)
                       (forall (?o - item) (not (blocking ?o ?y ?h))))
    :effect (and (in ?x ?y) (at ?x ?t) (hand-free ?h) (not (holding ?h ?x))
                 (not (in-hand ?x)) (not (set-down ?x))))

  (:action locate-on
    :parameters (?x - item ?s - item ?h - hand ?t - table)
    :precondition (and (holding ?h ?x) (not (blocker ?x)) (support ?s)
                       (robot-at ?t) (at ?s ?t) (reachable ?s ?h)
                       (forall (?o - item) (not (blocking ?o ?s ?h))))
    :effect (and (at ?x ?t) (set-down ?x)))

  (:action locate-at-place
    :parameters (?x - item ?s - item ?h - hand ?t - table)
    :precondition (and (holding ?h ?x) (place ?s) (near ?x ?s)
                       (robot-at ?t) (at ?s ?t) (reachable ?s ?h)
                       (forall (?o - item) (not (blocking ?o ?s ?h))))
    :effect (and (at ?x ?t) (set-down ?x)))

  (:action locate-table
    :parameters (?x - item ?h - hand ?t - table)
    :precondition (and (holding ?h ?x) (near ?x ?t) (robot-at ?t))
    :effect (and (at ?x ?t) (set-down ?x)))

  (:action locate-back
    :parameters (?x - item ?h - hand ?t - table)
    :precondition (and (holding ?h ?x) (origin ?x ?t) (robot-at ?t)
                       (not (blocker ?x)))
    :effect (and (at ?x ?t) (set-down ?x)))

  (:action release
    :parameters (?x - item ?h - hand)
    :precondition (and (holding ?h ?x) (set-down ?x))
    :effect (and (hand-free ?h) (not (holding ?h ?x)) (not (in-hand ?x))
                 (not (set-down ?x))))

  (:action push
    :parameters (?a - item ?h - hand ?t - table)
    :precondition (and (appliance ?a) (hand-free ?h) (robot-at ?t) (at ?a ?t))
    :effect (and (running ?a)))

  (:action wait
    :parameters (?a - item ?x - item ?t - table)
    :precondition (and (running ?a) (in ?x ?a) (robot-at ?t) (at ?a ?t))
    :effect (and (not (running ?a)) (toasted ?x)))

  (:action throw
    :parameters (?x - item ?y - item ?h - hand ?t - table)
    :precondition (and (holding ?h ?x) (throwable ?x) (not (blocker ?x)) (box ?y)
                       (robot-at ?t) (at ?y ?t) (reachable ?y ?h)
                       (forall (?o - item) (not (blocking ?o ?y ?h))))
    :effect (and (in ?x ?y) (at ?x ?t) (hand-free ?h) (not (holding ?h ?x))
                 (not (in-hand ?x)) (not (set-down ?x))))

  (:action go
    :parameters (?from - table ?to - table)
    :precondition (and (robot-at ?from)
                       (forall (?x - item) (not (set-down ?x))))
    :effect (and (not (robot-at ?from)) (robot-at ?to))))
