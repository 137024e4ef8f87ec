#pragma once

// Seeded, portable random numbers (docs/architecture.md s.11: "seed every random stream
// from (experiment seed, task id)").
//
// Why hand-written: the <random> engines are portable but the distributions
// (std::normal_distribution, std::student_t_distribution, even
// std::uniform_real_distribution) are not specified algorithm by algorithm, so
// libstdc++, libc++ and MSVC give different numbers for the same seed. Here
// every step is fixed:
//   - seeds of sub-streams: DeriveSeed(parent, id or name), built on the
//     SplitMix64 finaliser (Steele, Lea & Flood 2014) and FNV-1a for names;
//   - generator: xoshiro256** 1.0 (Blackman & Vigna 2018), its state filled
//     from the seed by SplitMix64 as its authors recommend;
//   - uniform doubles from the top 53 bits; normals by Marsaglia's polar
//     method; Student-t by Bailey's polar method (Math. Comp. 62, 1994);
//   - the only transcendental functions used are PortableLog/PortableExp
//     below, written with +, -, *, / and frexp/ldexp only, so nothing depends
//     on the platform's libm (std::sqrt is exact in IEEE-754).
// Results are therefore bit-identical on any IEEE-754 platform whose compiler
// does not contract a*b+c into fused multiply-adds (GCC and Clang in ISO C++
// mode on x86-64 do not; on FMA hardware build with -ffp-contract=off).
// tests/core/random_test.cc pins golden values.

#include <cstdint>
#include <string_view>

namespace hb {

// The SplitMix64 output function (a bijective 64-bit mix).
uint64_t Mix64(uint64_t x);

// One step of the SplitMix64 generator: advances *state by the golden gamma
// and returns Mix64 of it.
uint64_t SplitMix64Next(uint64_t* state);

// FNV-1a 64-bit hash of a name (stream names such as "synthetic_error").
uint64_t HashName(std::string_view name);

// Seed of the sub-stream `id` (or `name`) of the stream seeded by `parent`.
// Distinct ids give unrelated streams; chain calls for nested streams:
// DeriveSeed(DeriveSeed(DeriveSeed(seed, "synthetic_error"), camera), keypoint).
uint64_t DeriveSeed(uint64_t parent, uint64_t id);
uint64_t DeriveSeed(uint64_t parent, std::string_view name);
// Avoids the ambiguity of a string literal between the two overloads above.
inline uint64_t DeriveSeed(uint64_t parent, const char* name) {
  return DeriveSeed(parent, std::string_view(name));
}

// Natural logarithm from IEEE arithmetic only (error below
// 4.5e-16 max(|log x|, 1), and 4.5e-16 |log x| for x in [0.7, 1.4]). log(0) = -inf, log(inf) = inf, negative or NaN -> NaN.
double PortableLog(double x);
// Exponential from IEEE arithmetic only (relative error below 4.5e-16 where
// the result is a normal number). Overflows to inf above 709.78, underflows to 0
// below -745.13, NaN -> NaN.
double PortableExp(double x);

// xoshiro256** with portable distributions. Not thread-safe; one per stream.
class Rng {
 public:
  explicit Rng(uint64_t seed);
  // A generator with the given raw xoshiro256** state (not all zero), for
  // checking against the reference implementation's published outputs.
  static Rng FromState(uint64_t s0, uint64_t s1, uint64_t s2, uint64_t s3);

  // Next raw 64-bit output.
  uint64_t NextU64();
  // Uniform in [0, 1): the top 53 bits times 2^-53.
  double Uniform();
  // Uniform in (0, 1): (top 53 bits + 0.5) times 2^-53; never 0 or 1.
  double UniformOpen();
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n), unbiased (reject below 2^64 mod n, then mod n).
  // n must be > 0.
  uint64_t UniformInt(uint64_t n);
  // True with probability p (Uniform() < p).
  bool Bernoulli(double p) { return Uniform() < p; }
  // Standard normal (Marsaglia polar method; every second call returns the
  // cached partner of the previous pair).
  double Normal();
  double Normal(double mean, double stddev) { return mean + stddev * Normal(); }
  // Student-t with `dof` > 0 degrees of freedom (Bailey's polar method); an
  // infinite dof gives a standard normal. Variance dof / (dof - 2) for dof > 2.
  double StudentT(double dof);

 private:
  uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0;
};

}  // namespace hb
