<!--
  handbench right arm + hand on a thorax (MJCF, MuJoCo 2.2). Written for this project.

  Frames. Thorax (root) frame: x anterior, y to the subject's left, z up; origin in the
  mid-sagittal plane at the level of the jugular notch, half-way between the sternum and the
  spine. Every body frame below is aligned with the thorax frame in the neutral pose (all joint
  coordinates 0), except the forearm, which is tilted by the carrying angle (see "ulna"). The
  neutral pose is the natural standing posture: arm hanging, elbow extended, forearm mid-prone
  (palm facing medially, thumb anterior), fingers straight. With elbow_flexion = 90 deg the
  forearm is horizontal and points anteriorly (the armrest posture of the paper's recordings),
  thumb up.

  Hand frames (carpus, hand, fingers) in the neutral pose: -z distal, +x radial, +y palmar.
  Finger flexion is positive towards the palm; abduction is positive away from the middle
  finger (middle finger: radially); wrist_deviation is positive ulnarly; pronation is positive.

  Reference adult: stature H = 1.75 m (the stature the fractions below are multiplied with;
  a modelling choice for an adult male, not a cited value).
  Long bones as fractions of stature, from Drillis & Contini (1966) as tabulated in
  Winter D.A., Biomechanics and Motor Control of Human Movement, 4th ed. 2009, Fig. 4.1:
    upper arm (shoulder to elbow joint centre)   0.186 H = 0.3255 m
    forearm   (elbow to wrist joint centre)      0.146 H = 0.2555 m
    hand      (wrist to tip of middle finger)    0.108 H = 0.1890 m  (= hand length HL)
    shoulder width                               0.259 H = 0.4533 m  (joint centres placed
                                                 0.035 m medial of its ends: estimate)
  Digit segments as fractions of hand length HL, from Buchholz B., Armstrong T.J., Goldstein
  S.A. (1992) Anthropometric data for describing the kinematics of the human hand.
  Ergonomics 35(3):261-273, Table of segment length / hand length (joint centre to joint
  centre; distal segment to the tip):
              metacarpal  proximal  middle  distal
    thumb       0.251      0.196      -     0.158
    index       0.374      0.265    0.143   0.097
    middle      0.373      0.277    0.170   0.108
    ring        0.336      0.259    0.165   0.107
    little      0.295      0.206    0.117   0.093
  With HL = 0.189 m these give the lengths used below (metres, 4 decimals).
  Positions of the MCP/CMC joints across the palm, the epicondyles, styloids and the sternum,
  clavicle and shoulder landmarks are estimates for this reference adult (not from a source);
  they are marked "estimate".

  Joint ranges of motion (degrees) from the American Academy of Orthopaedic Surgeons, Joint
  Motion: Method of Measuring and Recording (1965), as reproduced in Norkin C.C. & White D.J.,
  Measurement of Joint Motion (AAOS column), unless marked otherwise:
    shoulder flexion 0-180, abduction 0-180, internal rotation 0-70, external rotation 0-90;
    elbow flexion 0-150; forearm pronation 0-80, supination 0-80; wrist flexion 0-80,
    extension 0-70, radial deviation 0-20, ulnar deviation 0-30; finger MCP flexion 0-90,
    hyperextension 0-45; PIP flexion 0-100; DIP flexion 0-90, extension 0-10; thumb MCP flexion
    0-50; thumb IP flexion 0-80, extension 0-20; thumb CMC abduction 0-70, flexion 0-15,
    extension 0-20.
  Elbow carrying angle 12 deg: within the 10-15 deg commonly reported for adults (e.g. Paraskevas
  G. et al. 2004, Folia Morphol 63(2):145-149, ~ 11-13 deg means); modelling choice.

  Ring and little CMC flexion are dependent coordinates: MuJoCo joint equality constraints tie
  them to the MCP flexion of the same digit (ratios 0.15 and 0.25, i.e. at most 13.5 and 22.5 deg
  over the MCP range, within the 4th/5th CMC mobility of about 10-15 and 20-30 deg reported by
  El-Shennawy M. et al. 2001, J Hand Surg Am 26(6):1030-1035; the ratios are a modelling choice).
  Their ranges cover what the couplings give over the MCP range -45..90 deg: ring -6.75..15
  (0.15 x -45 = -6.75 with the MCP hyperextended), little -11.25..25 (0.25 x -45); the upper
  limits 15 and 25 deg are the flexion mobility above.

  Geoms: capsules/ellipsoids approximating each segment, for occlusion rays and rendering; they
  carry no kinematic meaning. Sites: the 28 keypoints of the arm_hand_28 set (see the .map.yaml).
-->
<mujoco model="arm_hand_right">
  <compiler angle="degree" autolimits="false"/>
  <option gravity="0 0 0"/>

  <default>
    <joint type="hinge" limited="true" damping="0.1"/>
    <geom contype="0" conaffinity="0" density="1000" rgba="0.85 0.7 0.6 1"/>
    <site size="0.004" rgba="0.9 0.1 0.1 1"/>
  </default>

  <worldbody>
    <body name="thorax" pos="0 0 1.2">
      <freejoint name="root"/>
      <geom name="thorax" type="ellipsoid" pos="0 0 -0.2" size="0.11 0.16 0.26"/>
      <!-- sternum: jugular notch, on the anterior chest surface (estimate). -->
      <site name="sternum" pos="0.07 0 0"/>
      <!-- clavicle: mid-shaft of the right clavicle, half-way between the sternoclavicular
           (0.05 -0.025 0) and acromioclavicular (-0.01 -0.17 0.03) joints (estimate). -->
      <site name="clavicle" pos="0.02 -0.0975 0.015"/>

      <!-- Glenohumeral joint centre: y = -(0.4533/2 - 0.035) (Winter shoulder width, see
           header), 0.03 m below the jugular notch (estimate). -->
      <body name="humerus" pos="0 -0.1916 -0.03">
        <!-- Shoulder: plane of elevation (about the thorax vertical), elevation (about the
             axis that the plane of elevation has turned; 0 = arm hanging, plane 0 = frontal
             plane/abduction, plane 90 = sagittal plane/flexion), axial rotation about the
             humerus (positive = internal rotation). Ranges: elevation 0-180 (AAOS flexion and
             abduction 180); plane -90..130 (modelling choice covering extension to
             cross-body reaching); axial rotation -90 (external) .. 70 (internal), AAOS. -->
        <joint name="shoulder_elevation_plane" axis="0 0 1" range="-90 130"/>
        <joint name="shoulder_elevation" axis="-1 0 0" range="0 180"/>
        <joint name="shoulder_rotation" axis="0 0 1" range="-90 70"/>
        <geom name="humerus" type="capsule" fromto="0 0 -0.02 0 0 -0.30" size="0.04"/>
        <site name="shoulder" pos="0 0 0"/>
        <!-- Epicondyles on the elbow flexion axis, 0.035 m lateral and 0.040 m medial of the
             elbow centre (biepicondylar breadth 0.075 m: estimate). The flexion axis is
             (0, -cos 12, sin 12) in this frame, see "ulna". -->
        <site name="elbow_lateral" pos="0 -0.03423 -0.31822"/>
        <site name="elbow_medial" pos="0 0.03913 -0.33382"/>

        <!-- Elbow centre at the upper-arm length 0.3255 m below the shoulder. The forearm frame
             is turned by the carrying angle (12 deg, about x) so that the extended forearm
             deviates laterally; the flexion axis is perpendicular to the forearm, so the
             carrying angle vanishes at 90 deg flexion (forearm straight ahead). -->
        <body name="ulna" pos="0 0 -0.3255" euler="-12 0 0">
          <joint name="elbow_flexion" axis="0 -1 0" range="0 150"/>
          <geom name="ulna" type="capsule" fromto="-0.005 0.005 -0.01 -0.018 0 -0.235" size="0.018"/>
          <!-- Ulnar styloid (on the ulna: pronation does not move it), posterior in the
               mid-prone neutral pose (estimate). -->
          <site name="wrist_ulnar" pos="-0.025 0 -0.2475"/>

          <!-- Radius: origin at the centre of the radial head (capitulum), lateral of the elbow
               centre (estimate). Pronation/supination about the oblique radio-ulnar axis from
               the radial head to the ulnar head (-0.018 0 -0.245) in the ulna frame; the axis
               below is (radial head - ulnar head) normalised, pointing proximally.
               Range -80 (supination) .. 80 (pronation), AAOS; 0 = mid-prone. -->
          <body name="radius" pos="0 -0.02 -0.01">
            <joint name="pronation" axis="0.07622 -0.08469 0.99349" range="-80 80"/>
            <geom name="radius" type="capsule" fromto="0 0 -0.01 0.01 0.02 -0.235" size="0.018"/>
            <!-- Radial styloid, anterior (radial) in mid-prone, slightly proximal of the wrist
                 centre (estimate). -->
            <site name="wrist_radial" pos="0.028 0.02 -0.2405"/>

            <!-- Wrist centre (head of the capitate) at the forearm length 0.2555 m below the
                 elbow centre: (0 0 -0.2555) in the ulna frame. Deviation in the proximal
                 carpal row, flexion at the midcarpal level 0.005 m distal, on non-orthogonal
                 axes (78.7 deg apart: the deviation axis is tilted radially in the palmar
                 plane; modelling choice after the offset, non-orthogonal wrist axes of
                 the paper's model). Ranges: ulnar 30, radial 20; flexion 80, extension 70
                 (AAOS). -->
            <body name="carpus" pos="0 0.02 -0.2455">
              <joint name="wrist_deviation" axis="0.19612 0.98058 0" range="-20 30"/>
              <geom name="carpus" type="ellipsoid" pos="0 0 -0.005" size="0.025 0.014 0.012"/>
              <site name="wrist" pos="0 0 0"/>

              <body name="hand" pos="0 0 -0.005">
                <joint name="wrist_flexion" axis="1 0 0" range="-70 80"/>
                <geom name="palm" type="ellipsoid" pos="-0.006 0 -0.045" size="0.042 0.014 0.042"/>
                <!-- Index and middle metacarpals are rigid parts of the hand. MCP joint
                     centres: index 0.374 HL = 0.0707 m and middle 0.373 HL = 0.0705 m distal of
                     their CMC joints (Buchholz 1992); CMC/MCP positions across the palm
                     estimate. -->
                <geom name="index_metacarpal" type="capsule" fromto="0.014 0 -0.007 0.024 0 -0.072" size="0.008"/>
                <geom name="middle_metacarpal" type="capsule" fromto="0 0 -0.009 0 0 -0.074" size="0.008"/>

                <!-- Thumb: CMC (trapeziometacarpal) joint radial, palmar and just distal of the
                     wrist (estimate). The thumb frame is turned so that its -z runs along the
                     first metacarpal, pointing radially, palmarly and distally (0.55, 0.45,
                     -0.70), and its +y towards the pulp, which faces the fingers (thumb
                     opposed); +x is the flexion axis. Ranges: CMC flexion -20 (extension,
                     AAOS 20) .. 45, abduction -30 .. 40 about the neutral (which is already
                     abducted; AAOS total palmar abduction 70); modelling choice. -->
                <body name="thumb_metacarpal" pos="0.02 0.012 -0.01"
                      xyaxes="0.5976 0.3735 0.7096 -0.5822 0.8106 0.0636">
                  <joint name="thumb_cmc_flexion" axis="1 0 0" range="-20 45"/>
                  <joint name="thumb_cmc_abduction" axis="0 1 0" range="-30 40"/>
                  <geom name="thumb_metacarpal" type="capsule" fromto="0 0 -0.005 0 0 -0.042" size="0.01"/>
                  <site name="thumb_cmc" pos="0 0 0"/>
                  <!-- Thumb MCP at 0.251 HL = 0.0474 m (Buchholz 1992). Flexion 0-50 (AAOS) with
                       10 deg of hyperextension; abduction +-15 (modelling choice). -->
                  <body name="thumb_proximal" pos="0 0 -0.0474">
                    <joint name="thumb_mcp_flexion" axis="1 0 0" range="-10 50"/>
                    <joint name="thumb_mcp_abduction" axis="0 1 0" range="-15 15"/>
                    <geom name="thumb_proximal" type="capsule" fromto="0 0 -0.004 0 0 -0.033" size="0.009"/>
                    <site name="thumb_mcp" pos="0 0 0"/>
                    <!-- Thumb IP at 0.196 HL = 0.0370 m; IP flexion 80, extension 20 (AAOS). -->
                    <body name="thumb_distal" pos="0 0 -0.0370">
                      <joint name="thumb_ip_flexion" axis="1 0 0" range="-20 80"/>
                      <geom name="thumb_distal" type="capsule" fromto="0 0 -0.004 0 0 -0.024" size="0.008"/>
                      <site name="thumb_ip" pos="0 0 0"/>
                      <!-- Thumb tip at 0.158 HL = 0.0299 m. -->
                      <site name="thumb_tip" pos="0 0 -0.0299"/>
                    </body>
                  </body>
                </body>

                <!-- Index finger. MCP: abduction (about the palmar normal, positive radially
                     for the index) then flexion; abduction +-20 (modelling choice, about the
                     AAOS-era 20 deg finger abduction), flexion -45 (hyperextension) .. 90;
                     PIP 0 .. 100; DIP -10 .. 90 (AAOS). -->
                <body name="index_proximal" pos="0.024 0 -0.077">
                  <joint name="index_mcp_abduction" axis="0 -1 0" range="-20 20"/>
                  <joint name="index_mcp_flexion" axis="1 0 0" range="-45 90"/>
                  <geom name="index_proximal" type="capsule" fromto="0 0 -0.004 0 0 -0.046" size="0.0085"/>
                  <site name="index_mcp" pos="0 0 0"/>
                  <!-- PIP at proximal length 0.265 HL = 0.0501 m. -->
                  <body name="index_middle" pos="0 0 -0.0501">
                    <joint name="index_pip_flexion" axis="1 0 0" range="0 100"/>
                    <geom name="index_middle" type="capsule" fromto="0 0 -0.003 0 0 -0.024" size="0.0075"/>
                    <site name="index_pip" pos="0 0 0"/>
                    <!-- DIP at middle length 0.143 HL = 0.0270 m. -->
                    <body name="index_distal" pos="0 0 -0.0270">
                      <joint name="index_dip_flexion" axis="1 0 0" range="-10 90"/>
                      <geom name="index_distal" type="capsule" fromto="0 0 -0.003 0 0 -0.0155" size="0.0068"/>
                      <site name="index_dip" pos="0 0 0"/>
                      <!-- Tip at distal length 0.097 HL = 0.0183 m. -->
                      <site name="index_tip" pos="0 0 -0.0183"/>
                    </body>
                  </body>
                </body>

                <!-- Middle finger, ranges as the index; abduction positive radially. -->
                <body name="middle_proximal" pos="0 0 -0.0791">
                  <joint name="middle_mcp_abduction" axis="0 -1 0" range="-20 20"/>
                  <joint name="middle_mcp_flexion" axis="1 0 0" range="-45 90"/>
                  <geom name="middle_proximal" type="capsule" fromto="0 0 -0.004 0 0 -0.048" size="0.0088"/>
                  <site name="middle_mcp" pos="0 0 0"/>
                  <!-- PIP at 0.277 HL = 0.0524 m. -->
                  <body name="middle_middle" pos="0 0 -0.0524">
                    <joint name="middle_pip_flexion" axis="1 0 0" range="0 100"/>
                    <geom name="middle_middle" type="capsule" fromto="0 0 -0.003 0 0 -0.029" size="0.0078"/>
                    <site name="middle_pip" pos="0 0 0"/>
                    <!-- DIP at 0.170 HL = 0.0321 m. -->
                    <body name="middle_distal" pos="0 0 -0.0321">
                      <joint name="middle_dip_flexion" axis="1 0 0" range="-10 90"/>
                      <geom name="middle_distal" type="capsule" fromto="0 0 -0.003 0 0 -0.0175" size="0.007"/>
                      <site name="middle_dip" pos="0 0 0"/>
                      <!-- Tip at 0.108 HL = 0.0204 m. -->
                      <site name="middle_tip" pos="0 0 -0.0204"/>
                    </body>
                  </body>
                </body>

                <!-- Ring metacarpal: CMC4 (estimate) with dependent flexion on an oblique axis
                     (modelling choice); the MCP is 0.336 HL = 0.0635 m away (Buchholz 1992). -->
                <body name="ring_metacarpal" pos="-0.013 0 -0.0119">
                  <joint name="ring_cmc_flexion" axis="0.98058 0 0.19612" range="-6.75 15"/>
                  <geom name="ring_metacarpal" type="capsule" fromto="-0.001 0 -0.004 -0.006 0 -0.058" size="0.0078"/>
                  <!-- Ring finger: abduction positive ulnarly, other ranges as the index. -->
                  <body name="ring_proximal" pos="-0.007 0 -0.0631">
                    <joint name="ring_mcp_abduction" axis="0 1 0" range="-20 20"/>
                    <joint name="ring_mcp_flexion" axis="1 0 0" range="-45 90"/>
                    <geom name="ring_proximal" type="capsule" fromto="0 0 -0.004 0 0 -0.045" size="0.0083"/>
                    <site name="ring_mcp" pos="0 0 0"/>
                    <!-- PIP at 0.259 HL = 0.0490 m. -->
                    <body name="ring_middle" pos="0 0 -0.0490">
                      <joint name="ring_pip_flexion" axis="1 0 0" range="0 100"/>
                      <geom name="ring_middle" type="capsule" fromto="0 0 -0.003 0 0 -0.028" size="0.0073"/>
                      <site name="ring_pip" pos="0 0 0"/>
                      <!-- DIP at 0.165 HL = 0.0312 m. -->
                      <body name="ring_distal" pos="0 0 -0.0312">
                        <joint name="ring_dip_flexion" axis="1 0 0" range="-10 90"/>
                        <geom name="ring_distal" type="capsule" fromto="0 0 -0.003 0 0 -0.0172" size="0.0066"/>
                        <site name="ring_dip" pos="0 0 0"/>
                        <!-- Tip at 0.107 HL = 0.0202 m. -->
                        <site name="ring_tip" pos="0 0 -0.0202"/>
                      </body>
                    </body>
                  </body>
                </body>

                <!-- Little metacarpal: CMC5 (estimate), dependent flexion; MCP at 0.295 HL =
                     0.0558 m (Buchholz 1992). -->
                <body name="little_metacarpal" pos="-0.022 0 -0.0125">
                  <joint name="little_cmc_flexion" axis="0.98058 0 0.19612" range="-11.25 25"/>
                  <geom name="little_metacarpal" type="capsule" fromto="-0.002 0 -0.004 -0.014 0 -0.049" size="0.0075"/>
                  <body name="little_proximal" pos="-0.016 0 -0.05346">
                    <joint name="little_mcp_abduction" axis="0 1 0" range="-20 20"/>
                    <joint name="little_mcp_flexion" axis="1 0 0" range="-45 90"/>
                    <geom name="little_proximal" type="capsule" fromto="0 0 -0.004 0 0 -0.035" size="0.0075"/>
                    <site name="little_mcp" pos="0 0 0"/>
                    <!-- PIP at 0.206 HL = 0.0389 m. -->
                    <body name="little_middle" pos="0 0 -0.0389">
                      <joint name="little_pip_flexion" axis="1 0 0" range="0 100"/>
                      <geom name="little_middle" type="capsule" fromto="0 0 -0.003 0 0 -0.019" size="0.0066"/>
                      <site name="little_pip" pos="0 0 0"/>
                      <!-- DIP at 0.117 HL = 0.0221 m. -->
                      <body name="little_distal" pos="0 0 -0.0221">
                        <joint name="little_dip_flexion" axis="1 0 0" range="-10 90"/>
                        <geom name="little_distal" type="capsule" fromto="0 0 -0.003 0 0 -0.0146" size="0.006"/>
                        <site name="little_dip" pos="0 0 0"/>
                        <!-- Tip at 0.093 HL = 0.0176 m. -->
                        <site name="little_tip" pos="0 0 -0.0176"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <!-- Dependent coordinates: (q_cmc - ref) = a0 + a1 (q_mcp - ref) + ..., polycoef a0..a4. -->
    <joint name="ring_cmc_coupling" joint1="ring_cmc_flexion" joint2="ring_mcp_flexion" polycoef="0 0.15 0 0 0"/>
    <joint name="little_cmc_coupling" joint1="little_cmc_flexion" joint2="little_mcp_flexion" polycoef="0 0.25 0 0 0"/>
  </equality>
</mujoco>
