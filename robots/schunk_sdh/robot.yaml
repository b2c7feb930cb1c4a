name: schunk_sdh
urdf: schunk_sdh.urdf
base_link: sdh_mount
description: Schunk SDH three-finger hand (7 DOF; knuckle rotation shared by fingers 1 and 2, thumb base fixed)
actuated:                       # planning variables; SDHLibrary default acceleration 100 deg/s^2;
                                #   jerk 10x that per second (assumption, README)
  - name: sdh_knuckle_joint
    acceleration: 1.74533        # [rad/s^2]
    jerk: 17.45329               # [rad/s^3]
  - name: sdh_finger1_proximal_joint
    acceleration: 1.74533
    jerk: 17.45329
  - name: sdh_finger1_distal_joint
    acceleration: 1.74533
    jerk: 17.45329
  - name: sdh_finger2_proximal_joint
    acceleration: 1.74533
    jerk: 17.45329
  - name: sdh_finger2_distal_joint
    acceleration: 1.74533
    jerk: 17.45329
  - name: sdh_thumb_proximal_joint
    acceleration: 1.74533
    jerk: 17.45329
  - name: sdh_thumb_distal_joint
    acceleration: 1.74533
    jerk: 17.45329
couplings:                      # q[joint] = multiplier * q[master] + offset (one motor turns both bases)
  - joint: sdh_finger2_knuckle_joint
    master: sdh_knuckle_joint
    multiplier: -1.0
    offset: 0.0
home:                           # [rad] open hand: fingers 120 deg apart (knuckle pi/3), proximal links
                                #   leaning 0.2 rad outwards, distal links 0.2 rad inwards
  sdh_knuckle_joint: 1.047198
  sdh_finger1_proximal_joint: -0.2
  sdh_finger1_distal_joint: 0.4
  sdh_finger2_proximal_joint: -0.2
  sdh_finger2_distal_joint: 0.4
  sdh_thumb_proximal_joint: -0.2
  sdh_thumb_distal_joint: 0.4
interaction_points:             # on the pad (+x) side of each finger link; offsets [m] in the link frame
  - name: thumb_tip
    link: sdh_thumb_distal_link
    offset: [0.007, 0.0, 0.0685]   # end face, 4 mm from the pad edge
    role: thumb_tip
  - name: thumb_ip
    link: sdh_thumb_distal_link
    offset: [0.011, 0.0, 0.0]     # pad face at the distal joint
    role: thumb_ip
  - name: thumb_mcp
    link: sdh_thumb_proximal_link
    offset: [0.013, 0.0, 0.0]     # pad face at the proximal joint
    role: thumb_mcp
  - name: finger1_tip
    link: sdh_finger1_distal_link
    offset: [0.007, 0.0, 0.0685]   # end face, 4 mm from the pad edge
    role: finger1_tip
  - name: finger1_dip
    link: sdh_finger1_distal_link
    offset: [0.011, 0.0, 0.0]     # pad face at the distal joint
    role: finger1_dip
  - name: finger1_pip
    link: sdh_finger1_proximal_link
    offset: [0.013, 0.0, 0.0]     # pad face at the proximal joint
    role: finger1_pip
  - name: finger2_tip
    link: sdh_finger2_distal_link
    offset: [0.007, 0.0, 0.0685]   # end face, 4 mm from the pad edge
    role: finger2_tip
  - name: finger2_dip
    link: sdh_finger2_distal_link
    offset: [0.011, 0.0, 0.0]     # pad face at the distal joint
    role: finger2_dip
  - name: finger2_pip
    link: sdh_finger2_proximal_link
    offset: [0.013, 0.0, 0.0]     # pad face at the proximal joint
    role: finger2_pip
  - name: palm_center
    link: sdh_palm_link
    offset: [0.0, 0.0, 0.0745]     # centre of the palm's top face
    role: palm_center
proxy_surface:                  # triangles [m] in the link frame, CCW about the normal into the hand
  - link: sdh_palm_link
    part: palm
    triangles:                  # disk of radius 0.04 m on the top face, normal +z
      - [[0.0, 0.0, 0.0745], [0.04, 0.0, 0.0745], [0.03464, 0.02, 0.0745]]
      - [[0.0, 0.0, 0.0745], [0.03464, 0.02, 0.0745], [0.02, 0.03464, 0.0745]]
      - [[0.0, 0.0, 0.0745], [0.02, 0.03464, 0.0745], [0.0, 0.04, 0.0745]]
      - [[0.0, 0.0, 0.0745], [0.0, 0.04, 0.0745], [-0.02, 0.03464, 0.0745]]
      - [[0.0, 0.0, 0.0745], [-0.02, 0.03464, 0.0745], [-0.03464, 0.02, 0.0745]]
      - [[0.0, 0.0, 0.0745], [-0.03464, 0.02, 0.0745], [-0.04, 0.0, 0.0745]]
      - [[0.0, 0.0, 0.0745], [-0.04, 0.0, 0.0745], [-0.03464, -0.02, 0.0745]]
      - [[0.0, 0.0, 0.0745], [-0.03464, -0.02, 0.0745], [-0.02, -0.03464, 0.0745]]
      - [[0.0, 0.0, 0.0745], [-0.02, -0.03464, 0.0745], [0.0, -0.04, 0.0745]]
      - [[0.0, 0.0, 0.0745], [0.0, -0.04, 0.0745], [0.02, -0.03464, 0.0745]]
      - [[0.0, 0.0, 0.0745], [0.02, -0.03464, 0.0745], [0.03464, -0.02, 0.0745]]
      - [[0.0, 0.0, 0.0745], [0.03464, -0.02, 0.0745], [0.04, 0.0, 0.0745]]
  - link: sdh_thumb_proximal_link
    part: thumb
    triangles:                  # pad face x = +0.013, normal +x
      - [[0.013, -0.013, 0.003], [0.013, 0.013, 0.003], [0.013, 0.013, 0.04325]]
      - [[0.013, -0.013, 0.003], [0.013, 0.013, 0.04325], [0.013, -0.013, 0.04325]]
      - [[0.013, -0.013, 0.04325], [0.013, 0.013, 0.04325], [0.013, 0.013, 0.0835]]
      - [[0.013, -0.013, 0.04325], [0.013, 0.013, 0.0835], [0.013, -0.013, 0.0835]]
  - link: sdh_thumb_distal_link
    part: thumb
    triangles:                  # pad face x = +0.011, normal +x
      - [[0.011, -0.012, 0.003], [0.011, 0.012, 0.003], [0.011, 0.012, 0.03425]]
      - [[0.011, -0.012, 0.003], [0.011, 0.012, 0.03425], [0.011, -0.012, 0.03425]]
      - [[0.011, -0.012, 0.03425], [0.011, 0.012, 0.03425], [0.011, 0.012, 0.0655]]
      - [[0.011, -0.012, 0.03425], [0.011, 0.012, 0.0655], [0.011, -0.012, 0.0655]]
  - link: sdh_finger1_proximal_link
    part: finger1
    triangles:                  # pad face x = +0.013, normal +x
      - [[0.013, -0.013, 0.003], [0.013, 0.013, 0.003], [0.013, 0.013, 0.04325]]
      - [[0.013, -0.013, 0.003], [0.013, 0.013, 0.04325], [0.013, -0.013, 0.04325]]
      - [[0.013, -0.013, 0.04325], [0.013, 0.013, 0.04325], [0.013, 0.013, 0.0835]]
      - [[0.013, -0.013, 0.04325], [0.013, 0.013, 0.0835], [0.013, -0.013, 0.0835]]
  - link: sdh_finger1_distal_link
    part: finger1
    triangles:                  # pad face x = +0.011, normal +x
      - [[0.011, -0.012, 0.003], [0.011, 0.012, 0.003], [0.011, 0.012, 0.03425]]
      - [[0.011, -0.012, 0.003], [0.011, 0.012, 0.03425], [0.011, -0.012, 0.03425]]
      - [[0.011, -0.012, 0.03425], [0.011, 0.012, 0.03425], [0.011, 0.012, 0.0655]]
      - [[0.011, -0.012, 0.03425], [0.011, 0.012, 0.0655], [0.011, -0.012, 0.0655]]
  - link: sdh_finger2_proximal_link
    part: finger2
    triangles:                  # pad face x = +0.013, normal +x
      - [[0.013, -0.013, 0.003], [0.013, 0.013, 0.003], [0.013, 0.013, 0.04325]]
      - [[0.013, -0.013, 0.003], [0.013, 0.013, 0.04325], [0.013, -0.013, 0.04325]]
      - [[0.013, -0.013, 0.04325], [0.013, 0.013, 0.04325], [0.013, 0.013, 0.0835]]
      - [[0.013, -0.013, 0.04325], [0.013, 0.013, 0.0835], [0.013, -0.013, 0.0835]]
  - link: sdh_finger2_distal_link
    part: finger2
    triangles:                  # pad face x = +0.011, normal +x
      - [[0.011, -0.012, 0.003], [0.011, 0.012, 0.003], [0.011, 0.012, 0.03425]]
      - [[0.011, -0.012, 0.003], [0.011, 0.012, 0.03425], [0.011, -0.012, 0.03425]]
      - [[0.011, -0.012, 0.03425], [0.011, 0.012, 0.03425], [0.011, 0.012, 0.0655]]
      - [[0.011, -0.012, 0.03425], [0.011, 0.012, 0.0655], [0.011, -0.012, 0.0655]]
grasp_center:  # where a grasped object sits: 6 cm above the palm centre along the palm normal
  link: sdh_mount
  offset: [0.0, 0.0, 0.1345]
grip_torque_scale: 0.75        # the grip's closing torque, a fraction of the URDF efforts (verification; README: chosen
                                #   by measurement, not a hardware figure)
finger_map:                     # human finger -> SDH fingers: the thumb opposes fingers 1 and 2 (README)
  thumb: [thumb]
  index: [finger1]
  middle: [finger2]
  ring: [finger2]
  little: [finger2]
