// RVO2's Circle and Blocks setups (the numbers of snape/RVO2's examples Circle.cpp, Blocks.cpp
// and Roadmap.cpp) run on RVO2 itself: prints the step after which every agent is within the
// example's distance of its goal, the smallest gap between two agents over the run (negative:
// they overlap) and how many steps had an overlap. `reference circle | blocks [perturb | roadmap]` (Blocks.cpp perturbs the preferred
// velocities; Roadmap.cpp does, and follows its roadmap).
#include <RVO/RVO.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>
#include <cstring>
#include <map>
using namespace RVO;
static float minGap(RVOSimulator *sim) {
  float g = 1e9f;
  for (size_t i = 0; i < sim->getNumAgents(); ++i)
    for (size_t j = i + 1; j < sim->getNumAgents(); ++j) {
      float d = abs(sim->getAgentPosition(i) - sim->getAgentPosition(j)) - sim->getAgentRadius(i) - sim->getAgentRadius(j);
      if (d < g) g = d;
    }
  return g;
}
int main(int argc, char **argv) {
  bool blocks = argc > 1 && !strcmp(argv[1], "blocks");
  bool perturb = argc > 2 && !strcmp(argv[2], "perturb");
  RVOSimulator sim;
  std::vector<Vector2> goals;
  sim.setTimeStep(0.25f);
  float within;
  if (!blocks) {
    sim.setAgentDefaults(15.0f, 10, 10.0f, 10.0f, 1.5f, 2.0f);
    for (size_t i = 0; i < 250; ++i) {
      sim.addAgent(200.0f * Vector2(std::cos(i * 2.0f * M_PI / 250.0f), std::sin(i * 2.0f * M_PI / 250.0f)));
      goals.push_back(-sim.getAgentPosition(i));
    }
    within = 1.5f;
  } else {
    std::srand(1);
    sim.setAgentDefaults(15.0f, 10, 5.0f, 5.0f, 2.0f, 2.0f);
    for (size_t i = 0; i < 5; ++i) for (size_t j = 0; j < 5; ++j) {
      sim.addAgent(Vector2(55.0f + i * 10.0f, 55.0f + j * 10.0f)); goals.push_back(Vector2(-75.0f, -75.0f));
      sim.addAgent(Vector2(-55.0f - i * 10.0f, 55.0f + j * 10.0f)); goals.push_back(Vector2(75.0f, -75.0f));
      sim.addAgent(Vector2(55.0f + i * 10.0f, -55.0f - j * 10.0f)); goals.push_back(Vector2(-75.0f, 75.0f));
      sim.addAgent(Vector2(-55.0f - i * 10.0f, -55.0f - j * 10.0f)); goals.push_back(Vector2(75.0f, 75.0f));
    }
    std::vector<Vector2> o1 = {{-10, 40}, {-40, 40}, {-40, 10}, {-10, 10}};
    std::vector<Vector2> o2 = {{10, 40}, {10, 10}, {40, 10}, {40, 40}};
    std::vector<Vector2> o3 = {{10, -40}, {40, -40}, {40, -10}, {10, -10}};
    std::vector<Vector2> o4 = {{-10, -40}, {-10, -10}, {-40, -10}, {-40, -40}};
    sim.addObstacle(o1); sim.addObstacle(o2); sim.addObstacle(o3); sim.addObstacle(o4);
    sim.processObstacles();
    within = 20.0f;
  }
  bool roadmapMode = argc > 2 && !strcmp(argv[2], "roadmap");
  std::vector<Vector2> rm = {{-75,-75},{75,-75},{-75,75},{75,75},{-42,-42},{-42,-8},{-42,8},{-42,42},{-8,-42},{-8,-8},{-8,8},{-8,42},{8,-42},{8,-8},{8,8},{8,42},{42,-42},{42,-8},{42,8},{42,42}};
  std::vector<std::vector<float>> dist(rm.size(), std::vector<float>(4, 9e9f));
  std::vector<int> goalIdx;
  for (auto &g : goals) for (int k = 0; k < 4; ++k) if (absSq(g - rm[k]) == 0) goalIdx.push_back(k);
  if (roadmapMode) {
    for (int gi = 0; gi < 4; ++gi) {
      dist[gi][gi] = 0; std::vector<bool> done(rm.size(), false);
      for (size_t it = 0; it < rm.size(); ++it) {
        int u = -1; for (size_t k = 0; k < rm.size(); ++k) if (!done[k] && (u < 0 || dist[k][gi] < dist[u][gi])) u = k;
        done[u] = true;
        for (size_t v = 0; v < rm.size(); ++v) if (sim.queryVisibility(rm[u], rm[v], sim.getAgentRadius(0))) {
          float d = dist[u][gi] + abs(rm[v] - rm[u]); if (d < dist[v][gi]) dist[v][gi] = d; }
      }
    }
    std::srand(1);
  }
  float worst = 1e9f; int overlapSteps = 0;
  for (int step = 1; step <= 20000; ++step) {
    for (size_t i = 0; i < sim.getNumAgents(); ++i) {
      Vector2 g = goals[i] - sim.getAgentPosition(i);
      if (absSq(g) > 1.0f) g = normalize(g);
      if (roadmapMode) {
        float md = 9e9f; int mv = -1; Vector2 p = sim.getAgentPosition(i);
        for (size_t j = 0; j < rm.size(); ++j) { float d = abs(rm[j] - p) + dist[j][goalIdx[i]];
          if (d < md && sim.queryVisibility(p, rm[j], sim.getAgentRadius(i))) { md = d; mv = j; } }
        if (mv < 0) g = Vector2(); else if (absSq(rm[mv] - p) == 0) g = mv == goalIdx[i] ? Vector2() : normalize(rm[goalIdx[i]] - p); else g = normalize(rm[mv] - p);
        float angle = std::rand() * 2.0f * M_PI / RAND_MAX; float dd = std::rand() * 0.0001f / RAND_MAX;
        g = g + dd * Vector2(std::cos(angle), std::sin(angle));
      }
      if (perturb) {
        float angle = std::rand() * 2.0f * M_PI / RAND_MAX;
        float dist = std::rand() * 0.0001f / RAND_MAX;
        g = g + dist * Vector2(std::cos(angle), std::sin(angle));
      }
      sim.setAgentPrefVelocity(i, g);
    }
    sim.doStep();
    float gap = minGap(&sim);
    if (gap < worst) worst = gap;
    if (gap < 0) overlapSteps++;
    bool all = true;
    for (size_t i = 0; i < sim.getNumAgents(); ++i)
      if (absSq(sim.getAgentPosition(i) - goals[i]) > within * within) { all = false; break; }
    if (step % 250 == 0) {
      int n = 0; for (size_t i = 0; i < sim.getNumAgents(); ++i) if (absSq(sim.getAgentPosition(i) - goals[i]) <= within * within) n++;
      printf("step %d: %d in\n", step, n);
    }
    if (all) { printf("%s%s: all at goal after step %d (time %.2f); smallest gap between agents %.4f; %d steps with an overlap\n", blocks ? "blocks" : "circle", perturb ? " perturbed" : roadmapMode ? " roadmap" : "", step, sim.getGlobalTime(), worst, overlapSteps); return 0; }
  }
  printf("not done; worst gap %.4f\n", worst);
}
