# Shadow Dexterous Hand E series (right hand): 24 joints, 20 actuated (J1 coupled 1:1 to J2 on FF, MF,
# RF, LF). Sources and assumptions in README.md. Units: m, rad, s.
name: shadow_hand
urdf: shadow_hand.urdf
base_link: rh_mount
description: Shadow Dexterous Hand E series (right), 24 joints, 20 actuated, primitives only
actuated:  # planning variables in this order; acceleration = 5 v_max, jerk = 10 a_max (assumption)
  - name: rh_WRJ2
    acceleration: 5.0  # [rad/s^2]
    jerk: 50.0  # [rad/s^3]
  - name: rh_WRJ1
    acceleration: 5.0  # [rad/s^2]
    jerk: 50.0  # [rad/s^3]
  - name: rh_FFJ4
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_FFJ3
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_FFJ2
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_MFJ4
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_MFJ3
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_MFJ2
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_RFJ4
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_RFJ3
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_RFJ2
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_LFJ5
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_LFJ4
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_LFJ3
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_LFJ2
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_THJ5
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_THJ4
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_THJ3
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_THJ2
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
  - name: rh_THJ1
    acceleration: 10.0  # [rad/s^2]
    jerk: 100.0  # [rad/s^3]
couplings:  # q[joint] = multiplier * q[master] + offset (one tendon pair drives J1 + J2)
  - joint: rh_FFJ1
    master: rh_FFJ2
    multiplier: 1.0
    offset: 0.0
  - joint: rh_MFJ1
    master: rh_MFJ2
    multiplier: 1.0
    offset: 0.0
  - joint: rh_RFJ1
    master: rh_RFJ2
    multiplier: 1.0
    offset: 0.0
  - joint: rh_LFJ1
    master: rh_LFJ2
    multiplier: 1.0
    offset: 0.0
home:  # [rad] open hand, fingers slightly flexed, thumb a little opposed; J1 = J2 by the couplings
  rh_WRJ2: 0.0
  rh_WRJ1: 0.0
  rh_FFJ4: 0.0
  rh_FFJ3: 0.1
  rh_FFJ2: 0.15
  rh_MFJ4: 0.0
  rh_MFJ3: 0.1
  rh_MFJ2: 0.15
  rh_RFJ4: 0.0
  rh_RFJ3: 0.1
  rh_RFJ2: 0.15
  rh_LFJ5: 0.1
  rh_LFJ4: 0.0
  rh_LFJ3: 0.1
  rh_LFJ2: 0.15
  rh_THJ5: 0.3
  rh_THJ4: 0.6
  rh_THJ3: 0.0
  rh_THJ2: 0.1
  rh_THJ1: 0.2
grip_torque_scale: 0.2  # the grip's closing torque, a fraction of the URDF efforts (verification; README: not a
#   hardware figure)
palm_links:  # links a closing joint moves that are part of the palm: their surface, not their core, keeps out of objects
  - rh_lfmetacarpal  # LFJ5 cups the palm; the metacarpal is the palm's little-finger edge
interaction_points:  # [m] in the link frame, on the palm (pad) side of the link's collision surface
  - name: index_tip
    link: rh_ffdistal
    offset: [0.0, -0.008227, 0.02125]
    role: index_tip
  - name: index_dip
    link: rh_ffmiddle
    offset: [0.0, -0.0095, 0.025]
    role: index_dip
  - name: index_pip
    link: rh_ffproximal
    offset: [0.0, -0.0095, 0.045]
    role: index_pip
  - name: middle_tip
    link: rh_mfdistal
    offset: [0.0, -0.008227, 0.02125]
    role: middle_tip
  - name: middle_dip
    link: rh_mfmiddle
    offset: [0.0, -0.0095, 0.025]
    role: middle_dip
  - name: middle_pip
    link: rh_mfproximal
    offset: [0.0, -0.0095, 0.045]
    role: middle_pip
  - name: ring_tip
    link: rh_rfdistal
    offset: [0.0, -0.008227, 0.02125]
    role: ring_tip
  - name: ring_dip
    link: rh_rfmiddle
    offset: [0.0, -0.0095, 0.025]
    role: ring_dip
  - name: ring_pip
    link: rh_rfproximal
    offset: [0.0, -0.0095, 0.045]
    role: ring_pip
  - name: little_tip
    link: rh_lfdistal
    offset: [0.0, -0.008227, 0.02125]
    role: little_tip
  - name: little_dip
    link: rh_lfmiddle
    offset: [0.0, -0.0095, 0.025]
    role: little_dip
  - name: little_pip
    link: rh_lfproximal
    offset: [0.0, -0.0095, 0.045]
    role: little_pip
  - name: thumb_tip
    link: rh_thdistal
    offset: [0.0, -0.00866, 0.0225]
    role: thumb_tip
  - name: thumb_ip
    link: rh_thmiddle
    offset: [0.0, -0.01, 0.032]
    role: thumb_ip
  - name: thumb_mcp
    link: rh_thproximal
    offset: [0.0, -0.01, 0.038]
    role: thumb_mcp
  - name: wrist
    link: rh_wrist
    offset: [0.0, -0.015, 0.0]
    role: wrist
  - name: palm_center
    link: rh_palm
    offset: [0.011, -0.0125, 0.045]
    role: palm_center
proxy_surface:  # [m] in the link frame; CCW about the normal into the hand (-y of every link frame)
  - link: rh_palm
    part: palm
    triangles:
      - [[-0.018, -0.0125, 0.002], [0.011, -0.0125, 0.002], [-0.018, -0.0125, 0.030667]]
      - [[0.011, -0.0125, 0.002], [0.011, -0.0125, 0.030667], [-0.018, -0.0125, 0.030667]]
      - [[-0.018, -0.0125, 0.030667], [0.011, -0.0125, 0.030667], [-0.018, -0.0125, 0.059333]]
      - [[0.011, -0.0125, 0.030667], [0.011, -0.0125, 0.059333], [-0.018, -0.0125, 0.059333]]
      - [[-0.018, -0.0125, 0.059333], [0.011, -0.0125, 0.059333], [-0.018, -0.0125, 0.088]]
      - [[0.011, -0.0125, 0.059333], [0.011, -0.0125, 0.088], [-0.018, -0.0125, 0.088]]
      - [[0.011, -0.0125, 0.002], [0.04, -0.0125, 0.002], [0.011, -0.0125, 0.030667]]
      - [[0.04, -0.0125, 0.002], [0.04, -0.0125, 0.030667], [0.011, -0.0125, 0.030667]]
      - [[0.011, -0.0125, 0.030667], [0.04, -0.0125, 0.030667], [0.011, -0.0125, 0.059333]]
      - [[0.04, -0.0125, 0.030667], [0.04, -0.0125, 0.059333], [0.011, -0.0125, 0.059333]]
      - [[0.011, -0.0125, 0.059333], [0.04, -0.0125, 0.059333], [0.011, -0.0125, 0.088]]
      - [[0.04, -0.0125, 0.059333], [0.04, -0.0125, 0.088], [0.011, -0.0125, 0.088]]
  - link: rh_ffproximal
    part: index
    triangles:
      - [[-0.005, -0.0089, 0.002], [0.005, -0.0089, 0.002], [-0.005, -0.0089, 0.043]]
      - [[0.005, -0.0089, 0.002], [0.005, -0.0089, 0.043], [-0.005, -0.0089, 0.043]]
  - link: rh_ffmiddle
    part: index
    triangles:
      - [[-0.005, -0.0089, 0.002], [0.005, -0.0089, 0.002], [-0.005, -0.0089, 0.023]]
      - [[0.005, -0.0089, 0.002], [0.005, -0.0089, 0.023], [-0.005, -0.0089, 0.023]]
  - link: rh_ffdistal
    part: index
    triangles:
      - [[-0.005, -0.0089, 0.002], [0.005, -0.0089, 0.002], [-0.005, -0.0089, 0.0165]]
      - [[0.005, -0.0089, 0.002], [0.005, -0.0089, 0.0165], [-0.005, -0.0089, 0.0165]]
  - link: rh_mfproximal
    part: middle
    triangles:
      - [[-0.005, -0.0089, 0.002], [0.005, -0.0089, 0.002], [-0.005, -0.0089, 0.043]]
      - [[0.005, -0.0089, 0.002], [0.005, -0.0089, 0.043], [-0.005, -0.0089, 0.043]]
  - link: rh_mfmiddle
    part: middle
    triangles:
      - [[-0.005, -0.0089, 0.002], [0.005, -0.0089, 0.002], [-0.005, -0.0089, 0.023]]
      - [[0.005, -0.0089, 0.002], [0.005, -0.0089, 0.023], [-0.005, -0.0089, 0.023]]
  - link: rh_mfdistal
    part: middle
    triangles:
      - [[-0.005, -0.0089, 0.002], [0.005, -0.0089, 0.002], [-0.005, -0.0089, 0.0165]]
      - [[0.005, -0.0089, 0.002], [0.005, -0.0089, 0.0165], [-0.005, -0.0089, 0.0165]]
  - link: rh_rfproximal
    part: ring
    triangles:
      - [[-0.005, -0.0089, 0.002], [0.005, -0.0089, 0.002], [-0.005, -0.0089, 0.043]]
      - [[0.005, -0.0089, 0.002], [0.005, -0.0089, 0.043], [-0.005, -0.0089, 0.043]]
  - link: rh_rfmiddle
    part: ring
    triangles:
      - [[-0.005, -0.0089, 0.002], [0.005, -0.0089, 0.002], [-0.005, -0.0089, 0.023]]
      - [[0.005, -0.0089, 0.002], [0.005, -0.0089, 0.023], [-0.005, -0.0089, 0.023]]
  - link: rh_rfdistal
    part: ring
    triangles:
      - [[-0.005, -0.0089, 0.002], [0.005, -0.0089, 0.002], [-0.005, -0.0089, 0.0165]]
      - [[0.005, -0.0089, 0.002], [0.005, -0.0089, 0.0165], [-0.005, -0.0089, 0.0165]]
  - link: rh_lfproximal
    part: little
    triangles:
      - [[-0.005, -0.0089, 0.002], [0.005, -0.0089, 0.002], [-0.005, -0.0089, 0.043]]
      - [[0.005, -0.0089, 0.002], [0.005, -0.0089, 0.043], [-0.005, -0.0089, 0.043]]
  - link: rh_lfmiddle
    part: little
    triangles:
      - [[-0.005, -0.0089, 0.002], [0.005, -0.0089, 0.002], [-0.005, -0.0089, 0.023]]
      - [[0.005, -0.0089, 0.002], [0.005, -0.0089, 0.023], [-0.005, -0.0089, 0.023]]
  - link: rh_lfdistal
    part: little
    triangles:
      - [[-0.005, -0.0089, 0.002], [0.005, -0.0089, 0.002], [-0.005, -0.0089, 0.0165]]
      - [[0.005, -0.0089, 0.002], [0.005, -0.0089, 0.0165], [-0.005, -0.0089, 0.0165]]
  - link: rh_thproximal
    part: thumb
    triangles:
      - [[-0.005, -0.0094, 0.002], [0.005, -0.0094, 0.002], [-0.005, -0.0094, 0.036]]
      - [[0.005, -0.0094, 0.002], [0.005, -0.0094, 0.036], [-0.005, -0.0094, 0.036]]
  - link: rh_thmiddle
    part: thumb
    triangles:
      - [[-0.005, -0.0094, 0.002], [0.005, -0.0094, 0.002], [-0.005, -0.0094, 0.03]]
      - [[0.005, -0.0094, 0.002], [0.005, -0.0094, 0.03], [-0.005, -0.0094, 0.03]]
  - link: rh_thdistal
    part: thumb
    triangles:
      - [[-0.005, -0.0094, 0.002], [0.005, -0.0094, 0.002], [-0.005, -0.0094, 0.0175]]
      - [[0.005, -0.0094, 0.002], [0.005, -0.0094, 0.0175], [-0.005, -0.0094, 0.0175]]
grasp_center:  # where a grasped object sits: 5 cm in front of the palm face (palm faces -y)
  link: rh_palm
  offset: [0.011, -0.0625, 0.075]
finger_map:  # human finger -> this hand's fingers (role prefixes)
  thumb: [thumb]
  index: [index]
  middle: [middle]
  ring: [ring]
  little: [little]
