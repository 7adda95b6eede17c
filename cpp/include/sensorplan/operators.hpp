// The genetic operators of the engine (nsga2.hpp), as in Deb's reference C code (nsga2-v1.1):
// bounded simulated binary crossover (SBX, Eq. 7) and polynomial mutation (Eq. 8). Periodic
// variables (Problem::periodic) wrap around their range instead of being clamped.
#pragma once

#include "sensorplan/problem.hpp"
#include "sensorplan/random.hpp"

namespace sensorplan {

// Bounded SBX (Eq. 7; Deb & Agrawal 1995 with the bounded spread of Deb's nsga2-v1.1): with
// probability crossover_prob per pair, each variable crosses with probability 0.5.
void sbx_crossover(const Problem& problem, double crossover_prob, double crossover_eta, const double* parent1,
                   const double* parent2, double* child1, double* child2, Random& random);

// Bounded polynomial mutation (Eq. 8; nsga2-v1.1): each variable with probability mutation_prob.
void polynomial_mutation(const Problem& problem, double mutation_prob, double mutation_eta, double* x, Random& random);

}  // namespace sensorplan
