# Reading variant: I is the head's moment of inertia about the neck joint, M[theta,theta]
# = I only. The head mass then adds to the torso's horizontal inertia, as in harsha9, and
# does not couple x4 and theta. (Keeping the m5*l coupling with M[theta,theta] = I would
# make M indefinite with the paper's values: (m4+m5)*I < (m5*l)^2.)
extends: headrest10
name: headrest10_inertia_neck
description: headrest10 with I about the neck joint (M[theta,theta] = I)
inertia:
  m5_x: {coefficient: m5, of: {x4: 1}, description: "head mass moves horizontally with the torso"}
