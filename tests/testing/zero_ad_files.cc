#include "tests/testing/zero_ad_files.h"

#include <cstdint>
#include <cstring>

namespace posetransfer::testing {
namespace {

template <typename T>
void Put(std::string* out, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  out->append(raw, sizeof(T));
}

void PutState(std::string* out, const pipeline::BoneState& s) {
  for (int i = 0; i < 3; ++i) Put(out, s.translation[i]);
  Put(out, s.rotation.x());
  Put(out, s.rotation.y());
  Put(out, s.rotation.z());
  Put(out, s.rotation.w());
}

std::string WithHeader(const char* magic, uint32_t version, const std::string& body) {
  std::string out(magic, 4);
  Put(&out, version);
  Put(&out, static_cast<uint32_t>(body.size()));
  return out + body;
}

}  // namespace

std::string PmdBytes(const pipeline::ZeroAdModel& model) {
  std::string body;
  Put(&body, static_cast<uint32_t>(model.mesh.V.rows()));
  Put(&body, uint32_t{1});
  for (Eigen::Index v = 0; v < model.mesh.V.rows(); ++v) {
    for (int i = 0; i < 3; ++i) Put(&body, model.mesh.V(v, i));
    for (int i = 0; i < 5; ++i) Put(&body, 0.0f);  // normal, UV
    for (int k = 0; k < 4; ++k) {
      Put(&body, static_cast<uint8_t>(model.bones.empty() || model.bones[v][k] < 0 ? 0xFF
                                                                                 : model.bones[v][k]));
    }
    for (int k = 0; k < 4; ++k) Put(&body, model.weights.empty() ? 0.0f : model.weights[v][k]);
  }
  Put(&body, static_cast<uint32_t>(model.mesh.F.rows()));
  for (Eigen::Index f = 0; f < model.mesh.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) Put(&body, static_cast<uint16_t>(model.mesh.F(f, k)));
  }
  Put(&body, static_cast<uint32_t>(model.bind_states.size()));
  for (const pipeline::BoneState& s : model.bind_states) PutState(&body, s);
  Put(&body, static_cast<uint32_t>(model.prop_points.size()));
  for (const pipeline::PropPoint& p : model.prop_points) {
    Put(&body, static_cast<uint32_t>(p.name.size()));
    body += p.name;
    PutState(&body, p.state);
    Put(&body, static_cast<uint8_t>(p.bone < 0 ? 0xFF : p.bone));
  }
  return WithHeader("PSMD", 4, body);
}

std::string PsaBytes(const pipeline::ZeroAdAnimation& animation) {
  std::string body;
  Put(&body, uint32_t{4});
  body += "test";
  Put(&body, 1.0f);
  Put(&body, static_cast<uint32_t>(animation.num_bones));
  Put(&body, static_cast<uint32_t>(animation.frames.size()));
  for (const auto& frame : animation.frames) {
    for (const pipeline::BoneState& s : frame) PutState(&body, s);
  }
  return WithHeader("PSSA", 1, body);
}

pipeline::ZeroAdModel TwoBoneModel() {
  pipeline::ZeroAdModel model;
  model.mesh.V.resize(5, 3);
  model.mesh.V << 0, 0, 0, 1, 0, 0, 0, 2, 0, 1, 1, 0, 0, 0, 0;
  model.mesh.F.resize(3, 3);
  model.mesh.F << 0, 1, 3, 4, 3, 2, 1, 2, 3;
  model.bones = {{0, -1, -1, -1}, {0, -1, -1, -1}, {1, -1, -1, -1}, {0, 1, -1, -1},
                 {0, -1, -1, -1}};
  model.weights = {{1, 0, 0, 0}, {1, 0, 0, 0}, {1, 0, 0, 0}, {0.5f, 0.5f, 0, 0}, {1, 0, 0, 0}};
  model.bind_states.resize(2);
  model.bind_states[1].translation = Eigen::Vector3f(0, 1, 0);
  pipeline::PropPoint head;
  head.name = "head";
  head.bone = 1;
  head.state.translation = Eigen::Vector3f(0, 0.5f, 0);
  model.prop_points.push_back(head);
  return model;
}

pipeline::ZeroAdModel BipedModel() {
  pipeline::ZeroAdModel body;
  body.bind_states.resize(46);
  for (pipeline::BoneState& b : body.bind_states) b.translation = Eigen::Vector3f(0, 3, 0);
  const std::pair<int, Eigen::Vector3f> origins[] = {
      {0, {0, 2.2f, 0}},      {1, {0, 2.4f, 0}},     {2, {0, 2.55f, 0}},
      {3, {0, 2.8f, 0}},      {15, {0, 3.6f, 0}},    {30, {0.2f, 2.3f, 0}},
      {33, {-0.2f, 2.3f, 0}}, {32, {0.4f, 0.1f, 0}}, {35, {-0.4f, 0.1f, 0}}};
  for (const auto& [bone, at] : origins) body.bind_states[bone].translation = at;
  body.mesh.V.resize(5, 3);
  body.mesh.V << 0.4f, 0, -0.5f, 0.4f, 0, 0.2f, -0.4f, 0, -0.4f, -0.4f, 0, 0.1f, 0, 2.2f, 0;
  body.mesh.F.resize(2, 3);
  body.mesh.F << 0, 1, 4, 2, 3, 4;
  body.bones = {{32, 0, -1, -1}, {32, -1, -1, -1}, {35, -1, -1, -1}, {35, -1, -1, -1},
                {0, -1, -1, -1}};
  body.weights = {{0.7f, 0.3f, 0, 0}, {1, 0, 0, 0}, {1, 0, 0, 0}, {1, 0, 0, 0}, {1, 0, 0, 0}};
  return body;
}

}  // namespace posetransfer::testing
