#include "trj/body/skeleton.hpp"

namespace trj {

const Skeleton& smplSkeleton() {
  static const Skeleton s{
      {"pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2",
       "left_ankle", "right_ankle", "spine3", "left_foot", "right_foot", "neck",
       "left_collar", "right_collar", "head", "left_shoulder", "right_shoulder",
       "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hand", "right_hand"},
      {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21}};
  return s;
}

const Skeleton& smplhSkeleton() {
  static const Skeleton s = [] {
    Skeleton k;
    const Skeleton& b = smplSkeleton();
    k.names.assign(b.names.begin(), b.names.begin() + 22);
    k.parents.assign(b.parents.begin(), b.parents.begin() + 22);
    const char* fingers[] = {"index", "middle", "pinky", "ring", "thumb"};
    for (int side = 0; side < 2; ++side) {
      int wrist = side == 0 ? 20 : 21;
      std::string prefix = side == 0 ? "left_" : "right_";
      for (const char* f : fingers) {
        for (int seg = 1; seg <= 3; ++seg) {
          k.names.push_back(prefix + f + std::to_string(seg));
          k.parents.push_back(seg == 1 ? wrist : int(k.names.size()) - 2);
        }
      }
    }
    return k;
  }();
  return s;
}

}  // namespace trj
