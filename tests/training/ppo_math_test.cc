// Tests training/ppo_math.h: hand-written backprop of the PPO losses against central finite
// differences in double precision for every parameter tensor; Adam, grad clipping, running stats.
#include "autodig/training/ppo_math.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace autodig::training {
namespace {

using MatD = Eigen::MatrixXd;

struct Problem {
  DenseNet<double> pi{{5, 8, 7, 3}};
  DenseNet<double> vf{{5, 6, 1}};
  std::vector<double> pi_p, log_std, v_p;
  PpoMinibatch<double> mb;
  double clip = 0.2, ent = 0.01, vf_coef = 0.5;

  explicit Problem(std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    pi_p.resize(pi.num_params());
    v_p.resize(vf.num_params());
    pi.Init(pi_p.data(), &rng, 0.5);
    vf.Init(v_p.data(), &rng, 1.0);
    // Nonzero biases so their gradients are exercised away from the init.
    for (double& p : pi_p) p += 0.05 * StdNormal(&rng);
    for (double& p : v_p) p += 0.05 * StdNormal(&rng);
    log_std = {-0.5, -0.2, 0.1};
    const int B = 24;
    mb.obs.resize(5, B);
    mb.actions.resize(3, B);
    mb.old_logp.resize(B);
    mb.adv.resize(B);
    mb.returns.resize(B);
    for (int i = 0; i < B; ++i)
      for (int k = 0; k < 5; ++k) mb.obs(k, i) = StdNormal(&rng);
    typename DenseNet<double>::Workspace ws;
    pi.Forward(pi_p.data(), mb.obs, &ws);
    for (int i = 0; i < B; ++i) {
      for (int j = 0; j < 3; ++j)
        mb.actions(j, i) = ws.act.back()(j, i) + std::exp(log_std[j]) * StdNormal(&rng);
      const double logp =
          GaussianLogProb(mb.actions.col(i).data(), ws.act.back().col(i).data(), log_std.data(), 3);
      // Old log-probs off by up to ±0.5 so that ratios fall on both sides of the clip range.
      mb.old_logp[i] = logp + 0.5 * (2.0 * double(rng() % 1000) / 999.0 - 1.0);
      mb.adv[i] = StdNormal(&rng);
      mb.returns[i] = StdNormal(&rng);
    }
  }
  double Loss() {
    typename DenseNet<double>::Workspace ws;
    std::vector<double> g1(pi_p.size()), g2(3), g3(v_p.size());
    auto ps = PolicyLossAndGrad(pi, pi_p.data(), log_std.data(), mb, clip, ent, &ws, g1.data(),
                                g2.data());
    double v = ValueLossAndGrad(vf, v_p.data(), mb, vf_coef, &ws, g3.data());
    return ps.loss + vf_coef * v;
  }
};

// Max relative error |g - fd| / max(|g| + |fd|, 1e-6) for one tensor [begin, end) of `params`.
double CheckTensor(Problem* pr, std::vector<double>* params, std::size_t begin, std::size_t end,
                   const std::vector<double>& analytic) {
  const double h = 1e-6;
  double worst = 0;
  for (std::size_t i = begin; i < end; ++i) {
    const double keep = (*params)[i];
    (*params)[i] = keep + h;
    const double lp = pr->Loss();
    (*params)[i] = keep - h;
    const double lm = pr->Loss();
    (*params)[i] = keep;
    const double fd = (lp - lm) / (2 * h);
    const double g = analytic[i];
    worst = std::max(worst, std::abs(g - fd) / std::max(std::abs(g) + std::abs(fd), 1e-6));
  }
  return worst;
}

TEST(PpoMathTest, GradientsMatchFiniteDifferencesForEveryTensor) {
  Problem pr(42);
  typename DenseNet<double>::Workspace ws;
  std::vector<double> g_pi(pr.pi_p.size()), g_ls(3), g_v(pr.v_p.size());
  auto ps = PolicyLossAndGrad(pr.pi, pr.pi_p.data(), pr.log_std.data(), pr.mb, pr.clip, pr.ent, &ws,
                              g_pi.data(), g_ls.data());
  ValueLossAndGrad(pr.vf, pr.v_p.data(), pr.mb, pr.vf_coef, &ws, g_v.data());
  // Both branches of the clipped surrogate must be present for the test to mean something.
  ASSERT_GT(ps.clip_fraction, 0.1);
  ASSERT_LT(ps.clip_fraction, 0.9);

  // Measured worst relative error ~1e-8 (central differences, h = 1e-6); 1e-5 leaves margin
  // while still catching any wrong term (those give O(1) errors).
  const double kTol = 1e-5;
  auto check_net = [&](const DenseNet<double>& net, std::vector<double>* p,
                       const std::vector<double>& g, const std::string& name) {
    std::size_t off = 0;
    for (std::size_t l = 1; l < net.sizes().size(); ++l) {
      const std::size_t nw = std::size_t(net.sizes()[l]) * net.sizes()[l - 1];
      const std::size_t nb = std::size_t(net.sizes()[l]);
      const double ew = CheckTensor(&pr, p, off, off + nw, g);
      const double eb = CheckTensor(&pr, p, off + nw, off + nw + nb, g);
      std::printf("%s layer %zu: worst relative error W %.2e, b %.2e\n", name.c_str(), l, ew, eb);
      EXPECT_LT(ew, kTol) << name << " W" << l;
      EXPECT_LT(eb, kTol) << name << " b" << l;
      off += nw + nb;
    }
  };
  check_net(pr.pi, &pr.pi_p, g_pi, "policy");
  check_net(pr.vf, &pr.v_p, g_v, "value");
  const double els = CheckTensor(&pr, &pr.log_std, 0, 3, g_ls);
  std::printf("log_std: worst relative error %.2e\n", els);
  EXPECT_LT(els, kTol) << "log_std";
}

TEST(PpoMathTest, FloatMatchesDouble) {
  DenseNet<double> nd({6, 16, 16, 2});
  DenseNet<float> nf({6, 16, 16, 2});
  std::mt19937_64 rng(3);
  std::vector<double> pd(nd.num_params());
  nd.Init(pd.data(), &rng, 1.0);
  std::vector<float> pf(pd.begin(), pd.end());
  MatD x(6, 10);
  for (int i = 0; i < x.size(); ++i) x.data()[i] = StdNormal(&rng);
  Eigen::MatrixXf xf = x.cast<float>();
  DenseNet<double>::Workspace wd;
  DenseNet<float>::Workspace wf;
  nd.Forward(pd.data(), x, &wd);
  nf.Forward(pf.data(), xf, &wf);
  EXPECT_LT((wd.act.back() - wf.act.back().cast<double>()).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(PpoMathTest, OrthogonalInitHasOrthonormalRows) {
  DenseNet<double> n({8, 32, 4});
  std::mt19937_64 rng(5);
  std::vector<double> p(n.num_params());
  n.Init(p.data(), &rng, 1.0);
  Eigen::Map<MatD> W1(p.data(), 32, 8);  // tall: orthonormal columns × sqrt(2)
  EXPECT_LT((W1.transpose() * W1 - 2.0 * MatD::Identity(8, 8)).cwiseAbs().maxCoeff(), 1e-12);
  Eigen::Map<MatD> W2(p.data() + 32 * 9, 4, 32);  // wide: orthonormal rows × gain 1
  EXPECT_LT((W2 * W2.transpose() - MatD::Identity(4, 4)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(PpoMathTest, AdamFirstStepMovesEachParamByLr) {
  Adam adam;
  adam.lr = 0.01;
  adam.eps = 1e-8;
  adam.Resize(3);
  std::vector<float> p = {1, 2, 3}, g = {0.5f, -2.0f, 0.0f};
  adam.Step(p.data(), g.data(), 3);
  // Bias correction makes the first step lr * sign(g).
  EXPECT_NEAR(p[0], 0.99f, 1e-6);
  EXPECT_NEAR(p[1], 2.01f, 1e-6);
  EXPECT_EQ(p[2], 3.0f);
}

TEST(PpoMathTest, ClipGradNorm) {
  std::vector<float> g = {3, 4};
  EXPECT_NEAR(ClipGradNorm(g.data(), 2, 1.0), 5.0, 1e-9);
  EXPECT_NEAR(std::hypot(g[0], g[1]), 1.0, 1e-5);
  std::vector<float> small = {0.3f, 0.4f};
  ClipGradNorm(small.data(), 2, 1.0);
  EXPECT_EQ(small[0], 0.3f);
}

TEST(PpoMathTest, RunningMeanStdMatchesBatchStatistics) {
  RunningMeanStd r;
  r.Resize(2);
  std::mt19937_64 rng(9);
  std::vector<float> all;
  for (int batch = 0; batch < 7; ++batch) {
    std::vector<float> x(10 * 2);
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = float(3.0 + 2.0 * StdNormal(&rng));
    r.Update(x.data(), 10, 2);
    all.insert(all.end(), x.begin(), x.end());
  }
  for (int j = 0; j < 2; ++j) {
    double m = 0, v = 0;
    for (std::size_t i = 0; i < 70; ++i) m += all[i * 2 + j];
    m /= 70;
    for (std::size_t i = 0; i < 70; ++i) v += (all[i * 2 + j] - m) * (all[i * 2 + j] - m);
    v /= 70;
    // The 1e-4 prior count perturbs the estimate by ~1e-6 relative.
    EXPECT_NEAR(r.mean[std::size_t(j)], m, 1e-4);
    EXPECT_NEAR(r.var[std::size_t(j)], v, 1e-4 * v);
  }
}

}  // namespace
}  // namespace autodig::training
