# Reading variant: no gravity term on the head twist.
extends: headrest10
name: headrest10_no_gravity
description: headrest10 without the inverted-pendulum gravity term
remove:
  stiffness: [gravity]
