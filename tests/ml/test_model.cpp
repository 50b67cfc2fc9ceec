// The networks: shapes, the window state, and gradients reaching every module.
#include <gtest/gtest.h>

#include "support/meshes.hpp"
#include "trj/nn/model.hpp"

using namespace trj;
using namespace trj::test;

namespace {
ModelConfig smallConfig(Method method) {
  ModelConfig c;
  c.method = method;
  c.window = 8;
  c.posing_hidden = {32, 16};
  c.residual_hidden = {32};
  c.vertex_ode_hidden = {32};
  c.features.face_mlp = {16};
  c.features.face_out = 8;
  c.features.wks_eigenpairs = 12;
  c.features.wks_energies = 10;
  return c;
}
struct Fixture {
  Mesh mesh = jitter(icosphere(2), 0.02, 3);
  ModelConfig config;
  MeshFeatures features;
  explicit Fixture(Method method) : config(smallConfig(method)) {
    features = buildMeshFeatures(mesh, config, /*useCache=*/false);
  }
};
/// A model of the fixture's config initialised from `seed`, then 8 frames of random
/// poses (6 angles) and random betas, drawn in that order.
struct Seeded {
  TrjModel model;
  torch::Tensor poses, betas;
  Seeded(const Fixture& f, uint64_t seed)
      : model((torch::manual_seed(seed), f.config), 6), poses(torch::randn({8, 6})), betas(torch::randn({16})) {}
};
}  // namespace

TEST(Model, WindowShapesForEveryMethod) {
  for (Method m : {Method::trj, Method::njf, Method::vertex_ode}) {
    const std::string method = methodName(m);
    Fixture f(m);
    torch::manual_seed(1);
    TrjModel model(f.config, 6);
    SequenceState s = model->startSequence(f.features);
    torch::Tensor poses = torch::randn({8, 6}), betas = torch::randn({10});
    WindowOutput o = model->forwardWindow(f.features, poses, betas, 1.0 / 30, s);
    EXPECT_EQ(o.X.sizes(), (std::vector<int64_t>{8, f.mesh.numVertices(), 3})) << method;
    EXPECT_TRUE(torch::isfinite(o.X).all().item<bool>()) << method;
    if (method != "vertex_ode") {
      EXPECT_EQ(o.J.sizes(), (std::vector<int64_t>{8, f.mesh.numFaces(), 9})) << method;
    }
    // A second, shorter window continues from the state.
    WindowOutput o2 = model->forwardWindow(f.features, poses.narrow(0, 0, 5), betas, 1.0 / 30, s);
    EXPECT_EQ(o2.X.size(0), 5);
    EXPECT_EQ(s.window, 2);
  }
}

TEST(Model, ResidualStartsAtZeroAndIsCarriedAcrossWindows) {
  Fixture f(Method::trj);
  auto [model, poses, betas] = Seeded(f, 2);
  SequenceState s = model->startSequence(f.features);
  WindowOutput a = model->forwardWindow(f.features, poses, betas, 0.1, s);
  EXPECT_EQ(a.residual[0].abs().max().item<float>(), 0.0f);  // J^R(t_0) = 0
  EXPECT_GT(a.residual[7].abs().max().item<float>(), 0.0f);
  torch::Tensor carried = s.residual.clone();
  WindowOutput b = model->forwardWindow(f.features, poses, betas, 0.1, s);
  EXPECT_TRUE(torch::allclose(b.residual[0], carried));
}

TEST(Model, EveryParameterGetsAGradientAfterOneStep) {
  Fixture f(Method::trj);
  auto [model, poses, betas] = Seeded(f, 3);
  SequenceState s = model->startSequence(f.features);
  torch::Tensor target = f.features.restCentred.unsqueeze(0).expand({8, -1, -1}) * 1.1;
  // Two windows, so A^R reads a predicted residual, as in training.
  model->forwardWindow(f.features, poses, betas, 1.0 / 30, s);
  s.detach();
  WindowOutput o = model->forwardWindow(f.features, poses, betas, 1.0 / 30, s);
  torch::Tensor loss = (o.X - target).pow(2).sum(-1).mean() + 0.05 * o.J.pow(2).mean() +
                       (model->predictBetas(f.features) - betas).pow(2).mean();
  loss.backward();
  int checked = 0;
  for (const auto& p : model->named_parameters()) {
    ASSERT_TRUE(p.value().grad().defined()) << p.key();
    EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << p.key();
    ++checked;
  }
  EXPECT_GT(checked, 30);
}

TEST(Model, DetachSwitchStopsTheEncodersGradient) {
  Fixture f(Method::trj);
  f.config.attention.detach = true;
  f.config.attention.shared = true;
  torch::manual_seed(4);
  TrjModel model(f.config, 6);
  SequenceState s = model->startSequence(f.features);
  WindowOutput o = model->forwardWindow(f.features, torch::randn({8, 6}), torch::randn({16}), 1.0 / 30, s);
  o.X.pow(2).sum().backward();
  bool sawEncoder = false;
  for (const auto& p : model->named_parameters()) {
    EXPECT_EQ(p.key().find("encoder_r"), std::string::npos) << "shared: no second encoder";
    if (p.key().rfind("encoder_p", 0) == 0) {
      sawEncoder = true;
      EXPECT_TRUE(!p.value().grad().defined() || p.value().grad().abs().sum().item<double>() == 0.0) << p.key();
    }
  }
  EXPECT_TRUE(sawEncoder);
}

TEST(Model, NoGradInferenceMatchesTheGraphForward) {
  Fixture f(Method::trj);
  auto [model, poses, betas] = Seeded(f, 5);
  model->eval();
  SequenceState s1 = model->startSequence(f.features), s2 = model->startSequence(f.features);
  torch::Tensor a = model->forwardWindow(f.features, poses, betas, 1.0 / 30, s1).X;
  torch::NoGradGuard g;  // no graph: the inference path
  torch::Tensor b = model->forwardWindow(f.features, poses, betas, 1.0 / 30, s2).X;
  EXPECT_TRUE(torch::allclose(a, b, 1e-5, 1e-6));
}

TEST(Model, ResidualSwitchedOffLeavesThePosingJacobians) {
  Fixture f(Method::trj);
  auto [model, poses, betas] = Seeded(f, 5);
  SequenceState on = model->startSequence(f.features);
  WindowOutput full = model->forwardWindow(f.features, poses, betas, 0.1, on);
  model->setResidualEnabled(false);
  SequenceState off = model->startSequence(f.features);
  WindowOutput posing = model->forwardWindow(f.features, poses, betas, 0.1, off);
  EXPECT_FALSE(posing.residual.defined());
  // J = J^P, to rounding: the first window a model computes differs from later ones
  // by about an ulp of J's entries (about 1) in some products, so entries that are
  // near zero need the absolute tolerance.
  EXPECT_TRUE(torch::allclose(posing.J, full.posing, 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(posing.J, full.J - full.residual, 1e-5, 1e-6));
  EXPECT_FALSE(torch::allclose(posing.J, full.J));       // the residual did something
}

TEST(Model, FaceChunkedEncodersAtInferenceMatchTheGraphForward) {
  // More faces than one inference chunk of the attention encoders (2,048) and more
  // rows than one chunk of the per-frame MLPs (8,192 = 1 frame here); two
  // windows so that A^R reads a carried window too.
  ModelConfig config = smallConfig(Method::trj);
  Mesh mesh = icosphere(4);  // 5,120 faces
  MeshFeatures features = buildMeshFeatures(mesh, config, /*useCache=*/false);
  torch::manual_seed(6);
  TrjModel model(config, 6);
  model->eval();
  torch::Tensor poses = torch::randn({8, 6}), betas = torch::randn({16});
  SequenceState s1 = model->startSequence(features), s2 = model->startSequence(features);
  model->forwardWindow(features, poses, betas, 1.0 / 30, s1);
  torch::Tensor a = model->forwardWindow(features, poses, betas, 1.0 / 30, s1).J;
  torch::NoGradGuard g;
  model->forwardWindow(features, poses, betas, 1.0 / 30, s2);
  torch::Tensor b = model->forwardWindow(features, poses, betas, 1.0 / 30, s2).J;
  EXPECT_TRUE(torch::allclose(a, b, 1e-5, 1e-6));
}

TEST(Model, RestAnchorGivesTheRestJacobiansAtTheRestPose) {
  Fixture f(Method::njf);
  f.config.rest_anchor = true;
  torch::manual_seed(3);
  TrjModel model(f.config, 6);
  torch::NoGradGuard g;
  torch::Tensor poses = torch::zeros({4, 6});
  poses[2] = torch::randn({6});
  auto posing = [&](TrjModel& m) {
    SequenceState s = m->startSequence(f.features);
    return m->forwardWindow(f.features, poses, torch::zeros({10}), 1.0 / 30, s).posing;
  };
  torch::Tensor JP = posing(model);
  EXPECT_TRUE(torch::allclose(JP[0], f.features.J0, 0, 1e-6));
  EXPECT_TRUE(torch::allclose(JP[3], f.features.J0, 0, 1e-6));
  EXPECT_GT((JP[2] - f.features.J0).abs().max().item<double>(), 1e-4) << "other poses still deform";
  // Without the anchor, an untrained network's rest pose is not J0.
  f.config.rest_anchor = false;
  torch::manual_seed(3);
  TrjModel plain(f.config, 6);
  EXPECT_GT((posing(plain)[0] - f.features.J0).abs().max().item<double>(), 1e-4);
}

// ---- the residual's switches (docs/method.md section 4) -----------------------

namespace {
/// Two windows of a TRJ model built from `config` and seed 7: (J^R of the first, of
/// the second).
std::pair<torch::Tensor, torch::Tensor> twoWindows(const ModelConfig& config, const MeshFeatures& features,
                                                   const torch::Tensor& poses, const torch::Tensor& betas) {
  torch::manual_seed(7);
  TrjModel model(config, 6);
  model->eval();  // no dropout: the rows differ by the switch alone
  SequenceState s = model->startSequence(features);
  torch::Tensor a = model->forwardWindow(features, poses, betas, 0.1, s).residual;
  torch::Tensor b = model->forwardWindow(features, poses, betas, 0.1, s).residual;
  return {a, b};
}
}  // namespace

TEST(Model, FirstWindowAndTokenScaleChangeOnlyWhatTheyRead) {
  Fixture f(Method::trj);
  f.config.residual_init_gain = 1.0;  // a residual large enough to tell apart
  torch::manual_seed(8);
  torch::Tensor poses = torch::randn({8, 6}), betas = torch::randn({16});
  auto [a, b] = twoWindows(f.config, f.features, poses, betas);
  ModelConfig zeros = f.config;
  zeros.attention.first_window = "zeros";
  auto [za, zb] = twoWindows(zeros, f.features, poses, betas);
  EXPECT_GT((za - a).abs().max().item<double>(), 1e-4) << "the first window reads zeros instead of J0";
  ModelConfig scaled = f.config;
  scaled.attention.residual_token_scale = 100;
  auto [sa, sb] = twoWindows(scaled, f.features, poses, betas);
  // (Equal up to rounding: two identical runs in one process may differ in the last
  // bit, as allocations land at other alignments.)
  EXPECT_TRUE(torch::allclose(sa, a, 0, 1e-6)) << "the first window reads no residual tokens";
  EXPECT_GT((sb - b).abs().max().item<double>(), 1e-4) << "the second reads J^R scaled";
}

TEST(Model, ResidualFrameInputsReachFR) {
  const ModelConfig paper = smallConfig(Method::trj);
  const int64_t base = 3 * paper.jac_out + paper.beta_out + (1 + 2 * paper.time_frequencies);
  for (std::string input : {"none", "pose", "posing"}) {
    Fixture f(Method::trj);
    f.config.residual_frame_input = input;
    f.config.residual_init_gain = 1.0;
    torch::manual_seed(9);
    TrjModel model(f.config, 6);
    SequenceState s = model->startSequence(f.features);
    torch::Tensor poses = torch::randn({8, 6}), betas = torch::randn({16});
    WindowOutput o = model->forwardWindow(f.features, poses, betas, 0.1, s);
    EXPECT_EQ(o.residual.sizes(), (std::vector<int64_t>{8, f.mesh.numFaces(), 9})) << input;
    // f_R's first layer reads t and, with the switch, the frame's pose (6 values) or
    // its J^P through JacFC (jac_out values); those columns get a gradient.
    const int64_t extra = input == "pose" ? 6 : input == "posing" ? f.config.jac_out : 0;
    torch::Tensor w;
    for (const auto& p : model->named_parameters())
      if (p.key() == "residual.linear0.weight") w = p.value();
    ASSERT_TRUE(w.defined()) << input;
    ASSERT_EQ(w.size(1), base + extra) << input;
    o.residual.pow(2).sum().backward();
    if (extra > 0) EXPECT_GT(w.grad().narrow(1, base, extra).abs().sum().item<double>(), 0.0) << input;
    // With no graph (inference, chunked by frames: 5,120 faces make 6 frames a chunk
    // of the 8) the values are the same.
    MeshFeatures big = buildMeshFeatures(icosphere(4), f.config, /*useCache=*/false);
    model->eval();
    SequenceState s1 = model->startSequence(big), s2 = model->startSequence(big);
    torch::Tensor x = model->forwardWindow(big, poses, betas, 0.1, s1).residual;
    torch::NoGradGuard ng;
    torch::Tensor y = model->forwardWindow(big, poses, betas, 0.1, s2).residual;
    EXPECT_TRUE(torch::allclose(x, y, 1e-5, 1e-6)) << input;
  }
}

// ---- f_P's bone_blend head (a departure, config/model_config.hpp) ---------------

namespace {
/// global_rotation_6d features of one joint: the first two columns of R - I.
torch::Tensor sixD(const torch::Tensor& R) {
  torch::Tensor D = R - torch::eye(3);
  return torch::cat({D.select(1, 0), D.select(1, 1)});
}
/// The rotation by `angle` about the unit vector (x, y, z), Rodrigues.
torch::Tensor rotation(double angle, double x, double y, double z) {
  torch::Tensor k = torch::tensor({x, y, z}, torch::kFloat), K = torch::zeros({3, 3});
  K[0][1] = -z, K[0][2] = y, K[1][0] = z, K[1][2] = -x, K[2][0] = -y, K[2][1] = x;
  return torch::eye(3) + std::sin(angle) * K + (1 - std::cos(angle)) * K.matmul(K);
}
ModelConfig blendConfig() {
  ModelConfig c = smallConfig(Method::njf);
  c.pose = "global_rotation_6d";
  c.posing_head = "bone_blend";
  c.blend_hidden = {8};
  return c;
}
}  // namespace

TEST(Model, BoneBlendTurnsEachFaceWithItsJointsRotation) {
  Fixture f(Method::njf);
  f.config = blendConfig();
  torch::manual_seed(5);
  TrjModel model(f.config, 12);  // two joints besides the root
  torch::NoGradGuard g;
  // The MLP's part silenced (its last layer zero), the weights one-hot on joint 2
  // (the second after the root): every face's J^P must be G_2 J0.
  std::map<std::string, torch::Tensor> p;
  for (const auto& item : model->named_parameters()) p[item.key()] = item.value();
  ASSERT_TRUE(p.count("posing_blend.linear1.bias")) << "one hidden layer: linear0, linear1";
  p.at("posing.linear2.weight").zero_(), p.at("posing.linear2.bias").zero_();
  p.at("posing_blend.linear1.weight").zero_();
  p.at("posing_blend.linear1.bias").zero_()[2] = 40;
  const torch::Tensor R1 = rotation(0.7, 0, 0, 1), R2 = rotation(2.5, 0.6, 0, 0.8);
  const torch::Tensor poses = torch::stack({torch::cat({sixD(R1), sixD(R2)}), torch::zeros({12})});
  SequenceState s = model->startSequence(f.features);
  const torch::Tensor JP = model->forwardWindow(f.features, poses, torch::zeros({10}), 1.0 / 30, s).posing;
  const int64_t F = f.features.numFaces();
  const torch::Tensor J0 = f.features.J0.view({F, 3, 3});
  EXPECT_TRUE(torch::allclose(JP[0].view({F, 3, 3}), torch::matmul(R2, J0), 1e-4, 1e-5)) << "G_2 J0";
  EXPECT_TRUE(torch::allclose(JP[1], f.features.J0, 0, 1e-6)) << "the rest pose: every G is I";
  // Weights one-hot on the root: the identity, whatever the pose.
  p.at("posing_blend.linear1.bias").zero_()[0] = 40;
  SequenceState s2 = model->startSequence(f.features);
  EXPECT_TRUE(torch::allclose(model->forwardWindow(f.features, poses, torch::zeros({10}), 1.0 / 30, s2).posing[0],
                              f.features.J0, 0, 1e-5));
}

TEST(Model, BoneBlendIsOnlyWhereAskedAndTrainsItsWeights) {
  Fixture f(Method::njf);
  torch::manual_seed(5);
  TrjModel plain(f.config, 12);
  for (const auto& item : plain->named_parameters())
    EXPECT_NE(item.key().rfind("posing_blend", 0), 0u) << "the paper's f_P has no blend weights: " << item.key();
  f.config = blendConfig();
  torch::manual_seed(5);
  TrjModel model(f.config, 12);
  torch::Tensor poses = 0.3 * torch::randn({8, 12});
  SequenceState s = model->startSequence(f.features);
  WindowOutput o = model->forwardWindow(f.features, poses, torch::zeros({10}), 1.0 / 30, s);
  (o.X - 1.1 * f.features.restCentred.unsqueeze(0)).pow(2).sum().backward();
  int blend = 0;
  for (const auto& item : model->named_parameters())
    if (item.key().rfind("posing_blend", 0) == 0) {
      ++blend;
      ASSERT_TRUE(item.value().grad().defined()) << item.key();
      EXPECT_GT(item.value().grad().abs().sum().item<double>(), 0.0) << item.key();
    }
  EXPECT_EQ(blend, 4) << "two linear layers, weights and biases";
  // Without a graph, the same values.
  torch::NoGradGuard g;
  SequenceState s2 = model->startSequence(f.features);
  EXPECT_TRUE(torch::allclose(model->forwardWindow(f.features, poses, torch::zeros({10}), 1.0 / 30, s2).posing,
                              o.posing.detach(), 1e-5, 1e-6));
}

TEST(Model, BoneBlendWithoutGlobalRotationsIsAConfigErrorNamingTheKey) {
  const nlohmann::json j = {{"pose", "euler"}, {"posing_head", "bone_blend"}};
  try {
    parseConfig<ModelConfig>(j, "model.json");
    FAIL() << "bone_blend needs global_rotation_6d";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("posing_head"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("global_rotation_6d"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(parseConfig<ModelConfig>(nlohmann::json{{"pose", "global_rotation_6d"}, {"posing_head", "bone_blend"}},
                                           "model.json"));
}
