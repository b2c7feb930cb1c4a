# KCL Metamorphic Hand (serial-tree equivalent of the spherical five-bar palm).
# Generated with the URDF; every number's source or assumption is in README.md.
name: kcl_metamorphic
urdf: kcl_metamorphic.urdf
base_link: mh_mount
description: KCL Metamorphic hand, 5 fingers on a 2-DOF foldable palm (spherical five-bar as a tree)
actuated:                       # planning variables, in this order
  - name: mh_palm1_joint
    acceleration: 3.0         # [rad/s^2] assumption (2 x velocity limit)
    jerk: 30.0               # [rad/s^3] assumption
  - name: mh_palm2_joint
    acceleration: 3.0         # [rad/s^2] assumption (2 x velocity limit)
    jerk: 30.0               # [rad/s^3] assumption
  - name: mh_index_mcp_joint
    acceleration: 3.0         # [rad/s^2] assumption (2 x velocity limit)
    jerk: 30.0               # [rad/s^3] assumption
  - name: mh_index_pip_joint
    acceleration: 3.0         # [rad/s^2] assumption (2 x velocity limit)
    jerk: 30.0               # [rad/s^3] assumption
  - name: mh_middle_mcp_joint
    acceleration: 3.0         # [rad/s^2] assumption (2 x velocity limit)
    jerk: 30.0               # [rad/s^3] assumption
  - name: mh_middle_pip_joint
    acceleration: 3.0         # [rad/s^2] assumption (2 x velocity limit)
    jerk: 30.0               # [rad/s^3] assumption
  - name: mh_ring_mcp_joint
    acceleration: 3.0         # [rad/s^2] assumption (2 x velocity limit)
    jerk: 30.0               # [rad/s^3] assumption
  - name: mh_ring_pip_joint
    acceleration: 3.0         # [rad/s^2] assumption (2 x velocity limit)
    jerk: 30.0               # [rad/s^3] assumption
  - name: mh_little_mcp_joint
    acceleration: 3.0         # [rad/s^2] assumption (2 x velocity limit)
    jerk: 30.0               # [rad/s^3] assumption
  - name: mh_little_pip_joint
    acceleration: 3.0         # [rad/s^2] assumption (2 x velocity limit)
    jerk: 30.0               # [rad/s^3] assumption
  - name: mh_thumb_cmc_joint
    acceleration: 3.0         # [rad/s^2] assumption (2 x velocity limit)
    jerk: 30.0               # [rad/s^3] assumption
  - name: mh_thumb_mcp_joint
    acceleration: 3.0         # [rad/s^2] assumption (2 x velocity limit)
    jerk: 30.0               # [rad/s^3] assumption
  - name: mh_thumb_ip_joint
    acceleration: 3.0         # [rad/s^2] assumption (2 x velocity limit)
    jerk: 30.0               # [rad/s^3] assumption
couplings:                      # q[joint] = multiplier * q[master] + offset (one flexor per finger)
  - joint: mh_index_dip_joint
    master: mh_index_pip_joint
    multiplier: 1.0
    offset: 0.0
  - joint: mh_middle_dip_joint
    master: mh_middle_pip_joint
    multiplier: 1.0
    offset: 0.0
  - joint: mh_ring_dip_joint
    master: mh_ring_pip_joint
    multiplier: 1.0
    offset: 0.0
  - joint: mh_little_dip_joint
    master: mh_little_pip_joint
    multiplier: 1.0
    offset: 0.0
home:                           # [rad] palm flat, fingers and thumb open
  mh_palm1_joint: 0.0
  mh_palm2_joint: 0.0
  mh_index_mcp_joint: 0.0
  mh_index_pip_joint: 0.0
  mh_middle_mcp_joint: 0.0
  mh_middle_pip_joint: 0.0
  mh_ring_mcp_joint: 0.0
  mh_ring_pip_joint: 0.0
  mh_little_mcp_joint: 0.0
  mh_little_pip_joint: 0.0
  mh_thumb_cmc_joint: 0.0
  mh_thumb_mcp_joint: 0.0
  mh_thumb_ip_joint: 0.0
interaction_points:             # pads on the palmar side (-y of each phalanx frame); on the collision surface
  - name: index_tip
    link: mh_index_distal_link
    offset: [0.0, -0.009, 0.016]
    role: index_tip
  - name: index_dip
    link: mh_index_distal_link
    offset: [0.0, -0.009, 0.0]
    role: index_dip
  - name: index_pip
    link: mh_index_middle_link
    offset: [0.0, -0.009, 0.0]
    role: index_pip
  - name: middle_tip
    link: mh_middle_distal_link
    offset: [0.0, -0.009, 0.016]
    role: middle_tip
  - name: middle_dip
    link: mh_middle_distal_link
    offset: [0.0, -0.009, 0.0]
    role: middle_dip
  - name: middle_pip
    link: mh_middle_middle_link
    offset: [0.0, -0.009, 0.0]
    role: middle_pip
  - name: ring_tip
    link: mh_ring_distal_link
    offset: [0.0, -0.009, 0.016]
    role: ring_tip
  - name: ring_dip
    link: mh_ring_distal_link
    offset: [0.0, -0.009, 0.0]
    role: ring_dip
  - name: ring_pip
    link: mh_ring_middle_link
    offset: [0.0, -0.009, 0.0]
    role: ring_pip
  - name: little_tip
    link: mh_little_distal_link
    offset: [0.0, -0.009, 0.016]
    role: little_tip
  - name: little_dip
    link: mh_little_distal_link
    offset: [0.0, -0.009, 0.0]
    role: little_dip
  - name: little_pip
    link: mh_little_middle_link
    offset: [0.0, -0.009, 0.0]
    role: little_pip
  - name: thumb_tip
    link: mh_thumb_distal_link
    offset: [0.0, -0.01, 0.015]
    role: thumb_tip
  - name: thumb_ip
    link: mh_thumb_distal_link
    offset: [0.0, -0.01, 0.0]
    role: thumb_ip
  - name: wrist
    link: mh_palm_link
    offset: [0.0, 0.0, 0.0]
    role: wrist
  - name: palm_center
    link: mh_palm_link
    offset: [0.005, -0.01, 0.045]
    role: palm_center
proxy_surface:                  # CCW about the normal pointing into the hand (palmar)
  - link: mh_index_proximal_link
    part: index
    triangles:
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.001], [0.0, -0.009, 0.044]]
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.044], [-0.005785, -0.006894, 0.044]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.001], [0.005785, -0.006894, 0.044]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.044], [0.0, -0.009, 0.044]]
  - link: mh_index_middle_link
    part: index
    triangles:
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.001], [0.0, -0.009, 0.024]]
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.024], [-0.005785, -0.006894, 0.024]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.001], [0.005785, -0.006894, 0.024]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.024], [0.0, -0.009, 0.024]]
  - link: mh_index_distal_link
    part: index
    triangles:
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.001], [0.0, -0.009, 0.016]]
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.016], [-0.005785, -0.006894, 0.016]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.001], [0.005785, -0.006894, 0.016]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.016], [0.0, -0.009, 0.016]]
  - link: mh_middle_proximal_link
    part: middle
    triangles:
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.001], [0.0, -0.009, 0.044]]
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.044], [-0.005785, -0.006894, 0.044]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.001], [0.005785, -0.006894, 0.044]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.044], [0.0, -0.009, 0.044]]
  - link: mh_middle_middle_link
    part: middle
    triangles:
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.001], [0.0, -0.009, 0.024]]
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.024], [-0.005785, -0.006894, 0.024]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.001], [0.005785, -0.006894, 0.024]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.024], [0.0, -0.009, 0.024]]
  - link: mh_middle_distal_link
    part: middle
    triangles:
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.001], [0.0, -0.009, 0.016]]
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.016], [-0.005785, -0.006894, 0.016]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.001], [0.005785, -0.006894, 0.016]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.016], [0.0, -0.009, 0.016]]
  - link: mh_ring_proximal_link
    part: ring
    triangles:
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.001], [0.0, -0.009, 0.044]]
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.044], [-0.005785, -0.006894, 0.044]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.001], [0.005785, -0.006894, 0.044]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.044], [0.0, -0.009, 0.044]]
  - link: mh_ring_middle_link
    part: ring
    triangles:
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.001], [0.0, -0.009, 0.024]]
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.024], [-0.005785, -0.006894, 0.024]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.001], [0.005785, -0.006894, 0.024]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.024], [0.0, -0.009, 0.024]]
  - link: mh_ring_distal_link
    part: ring
    triangles:
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.001], [0.0, -0.009, 0.016]]
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.016], [-0.005785, -0.006894, 0.016]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.001], [0.005785, -0.006894, 0.016]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.016], [0.0, -0.009, 0.016]]
  - link: mh_little_proximal_link
    part: little
    triangles:
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.001], [0.0, -0.009, 0.044]]
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.044], [-0.005785, -0.006894, 0.044]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.001], [0.005785, -0.006894, 0.044]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.044], [0.0, -0.009, 0.044]]
  - link: mh_little_middle_link
    part: little
    triangles:
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.001], [0.0, -0.009, 0.024]]
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.024], [-0.005785, -0.006894, 0.024]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.001], [0.005785, -0.006894, 0.024]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.024], [0.0, -0.009, 0.024]]
  - link: mh_little_distal_link
    part: little
    triangles:
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.001], [0.0, -0.009, 0.016]]
      - [[-0.005785, -0.006894, 0.001], [0.0, -0.009, 0.016], [-0.005785, -0.006894, 0.016]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.001], [0.005785, -0.006894, 0.016]]
      - [[0.0, -0.009, 0.001], [0.005785, -0.006894, 0.016], [0.0, -0.009, 0.016]]
  - link: mh_thumb_metacarpal_link
    part: thumb
    triangles:
      - [[-0.006428, -0.00766, 0.001], [0.0, -0.01, 0.001], [0.0, -0.01, 0.039]]
      - [[-0.006428, -0.00766, 0.001], [0.0, -0.01, 0.039], [-0.006428, -0.00766, 0.039]]
      - [[0.0, -0.01, 0.001], [0.006428, -0.00766, 0.001], [0.006428, -0.00766, 0.039]]
      - [[0.0, -0.01, 0.001], [0.006428, -0.00766, 0.039], [0.0, -0.01, 0.039]]
  - link: mh_thumb_proximal_link
    part: thumb
    triangles:
      - [[-0.006428, -0.00766, 0.001], [0.0, -0.01, 0.001], [0.0, -0.01, 0.029]]
      - [[-0.006428, -0.00766, 0.001], [0.0, -0.01, 0.029], [-0.006428, -0.00766, 0.029]]
      - [[0.0, -0.01, 0.001], [0.006428, -0.00766, 0.001], [0.006428, -0.00766, 0.029]]
      - [[0.0, -0.01, 0.001], [0.006428, -0.00766, 0.029], [0.0, -0.01, 0.029]]
  - link: mh_thumb_distal_link
    part: thumb
    triangles:
      - [[-0.006428, -0.00766, 0.001], [0.0, -0.01, 0.001], [0.0, -0.01, 0.015]]
      - [[-0.006428, -0.00766, 0.001], [0.0, -0.01, 0.015], [-0.006428, -0.00766, 0.015]]
      - [[0.0, -0.01, 0.001], [0.006428, -0.00766, 0.001], [0.006428, -0.00766, 0.015]]
      - [[0.0, -0.01, 0.001], [0.006428, -0.00766, 0.015], [0.0, -0.01, 0.015]]
  - link: mh_palm_link
    part: palm
    triangles:
      - [[0.0, -0.01, 0.0], [0.04, -0.01, 0.057126], [0.04, -0.01, 0.09]]
      - [[0.0, -0.01, 0.0], [0.04, -0.01, 0.09], [0.0, -0.01, 0.09]]
  - link: mh_palm1_link
    part: palm
    triangles:
      - [[0.0, -0.01, 0.01], [0.02, -0.01, 0.01], [0.02, -0.01, 0.06]]
      - [[0.0, -0.01, 0.01], [0.02, -0.01, 0.06], [0.0, -0.01, 0.06]]
  - link: mh_palm2_link
    part: palm
    triangles:
      - [[-0.04, -0.01, 0.0], [-0.02, -0.01, 0.0], [-0.02, -0.01, 0.03]]
      - [[-0.04, -0.01, 0.0], [-0.02, -0.01, 0.03], [-0.04, -0.01, 0.03]]
      - [[-0.04, -0.01, 0.03], [-0.02, -0.01, 0.03], [-0.02, -0.01, 0.06]]
      - [[-0.04, -0.01, 0.03], [-0.02, -0.01, 0.06], [-0.04, -0.01, 0.06]]
      - [[-0.04, -0.01, 0.06], [-0.02, -0.01, 0.06], [-0.02, -0.01, 0.09]]
      - [[-0.04, -0.01, 0.06], [-0.02, -0.01, 0.09], [-0.04, -0.01, 0.09]]
      - [[-0.02, -0.01, 0.0], [0.0, -0.01, 0.0], [0.0, -0.01, 0.03]]
      - [[-0.02, -0.01, 0.0], [0.0, -0.01, 0.03], [-0.02, -0.01, 0.03]]
      - [[-0.02, -0.01, 0.03], [0.0, -0.01, 0.03], [0.0, -0.01, 0.06]]
      - [[-0.02, -0.01, 0.03], [0.0, -0.01, 0.06], [-0.02, -0.01, 0.06]]
      - [[-0.02, -0.01, 0.06], [0.0, -0.01, 0.06], [0.0, -0.01, 0.09]]
      - [[-0.02, -0.01, 0.06], [0.0, -0.01, 0.09], [-0.02, -0.01, 0.09]]
grasp_center:                   # where a grasped object sits: 5 cm in front of the palm face (palm faces -y)
  link: mh_palm_link
  offset: [0.0, -0.06, 0.07]
contact_timestep: 0.0020833333333333333  # [s] 1/480 s: the verification's step once the hand holds the object
                                #   (README, PyBullet notes: at 1/240 s the light finger links left their limits)
finger_map:                     # identity: five anthropomorphic fingers
  thumb: [thumb]
  index: [index]
  middle: [middle]
  ring: [ring]
  little: [little]
