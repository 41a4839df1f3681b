// The built-in NAO H25 V5 numbers. Sources are in ../shared/docs/nao.md: link lengths §1.1
// (H25 Links V3.3, checked against the V5 URDF), limits §1.4 (URDF V5 values), no-load
// velocities §1.5 (URDF), HeadYaw→HeadPitch table §1.6. No separate V6 table was found (§6),
// so V6 uses these values too. config/nao_v5.json holds the same numbers (a test keeps them equal).
#include "core/kinematics/nao_model.hpp"

namespace startle::kinematics {

NaoModelSpec nao_model_default_spec() {
  constexpr double mm = 1e-3;
  NaoModelSpec s;
  s.name = "NAO H25 V5 (V6 assumed identical)";
  s.lengths = {126.50 * mm, 98.00 * mm, 100.00 * mm, 105.00 * mm, 15.00 * mm, 55.95 * mm, 57.75 * mm, 12.31 * mm};
  // Velocities are the URDF's no-load figures (nao.md §1.5); loaded motors manage ~75 %.
  constexpr double v_a = 8.26797, v_b = 7.19407, v_wrist = 24.6229;
  s.joints = {
      {"HeadYaw", -2.08567, 2.08567, v_a},
      {"HeadPitch", -0.671952, 0.514872, v_b},
      {"LShoulderPitch", -2.08567, 2.08567, v_a},
      {"LShoulderRoll", -0.314159, 1.32645, v_b},
      {"LElbowYaw", -2.08567, 2.08567, v_a},
      {"LElbowRoll", -1.54462, -0.0349066, v_b},
      {"LWristYaw", -1.82387, 1.82387, v_wrist},
      {"RShoulderPitch", -2.08567, 2.08567, v_a},
      {"RShoulderRoll", -1.32645, 0.314159, v_b},
      {"RElbowYaw", -2.08567, 2.08567, v_a},
      {"RElbowRoll", 0.0349066, 1.54462, v_b},
      {"RWristYaw", -1.82387, 1.82387, v_wrist},
  };
  s.head_pitch_table = {
      {-2.086017, -0.449073, 0.330041}, {-1.526988, -0.330041, 0.200015}, {-1.089958, -0.430049, 0.300022},
      {-0.903033, -0.479965, 0.330041}, {-0.756077, -0.548033, 0.370010}, {-0.486074, -0.671951, 0.422021},
      {0.000000, -0.671951, 0.515047},  {0.486074, -0.671951, 0.422021},  {0.756077, -0.548033, 0.370010},
      {0.903033, -0.479965, 0.330041},  {1.089958, -0.430049, 0.300022},  {1.526988, -0.330041, 0.200015},
      {2.086017, -0.449073, 0.330041},
  };
  // Collision capsules are our own approximation of the shells (not from a source): a head
  // capsule that contains the camera and microphone points of nao.md §2, a neck, and a torso
  // of two vertical capsules 140 mm wide and 90 mm deep (a hanging arm clears it).
  s.arm_radii = {30 * mm, 25 * mm, 25 * mm};
  s.body = {
      {"head", "head", {5 * mm, 0, 171.5 * mm}, {5 * mm, 0, 196.5 * mm}, 65 * mm},
      {"neck", "head", {0, 0, 90 * mm}, {0, 0, 126.5 * mm}, 25 * mm},
      {"torso_left", "torso", {-5 * mm, 25 * mm, -60 * mm}, {-5 * mm, 25 * mm, 85 * mm}, 45 * mm},
      {"torso_right", "torso", {-5 * mm, -25 * mm, -60 * mm}, {-5 * mm, -25 * mm, 85 * mm}, 45 * mm},
  };
  return s;
}

}  // namespace startle::kinematics
