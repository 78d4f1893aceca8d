#pragma once
// The vertical profile of the suspended cloud over the open gap (docs/design.md section 2.3.8).
//
// The ROM carries two moments of the suspension per cell: its volume m = int c dz and its
// relative first moment n = int c sigma dz, sigma = (z - h) / G the height over the bank in units
// of the open gap G. Their ratio zeta = n / m (0 .. 1; 1/2 for a uniform cloud) is the cloud's mean height. The profile
// that closes the moment equations is a cloud uniform from the bank up to sigma = a with an
// exponential tail of length l above it:
//   c(sigma) = c_0            for sigma <= a,
//   c(sigma) = c_0 exp(-(sigma - a) / l)   above,
// with l^2 = lambda^2 + 2 lambda (1 - a) a / (a + l_e), lambda = 1 / Pe = eps / (w_s G): the exact
// equilibrium length lambda (the profile where settling balances mixing, w_s c + eps dc/dz = 0),
// widened by the diffusing top edge of the falling cloud. A sharp edge at z_e that has fallen 1 - z_e
// (gap units) diffuses for t = (1 - z_e) G / w_s into (c_0 / 2) erfc(s / (2 sqrt(eps t))), whose first
// moment exceeds the sharp edge's by eps t. A tail of length l from a = z_e - l carries the same mass
// and exceeds it by l^2 / 2, so the tail that holds the edge's first moment has
// l_e^2 = 2 lambda (1 - a - l_e), i.e. (lambda + l_e)^2 = lambda^2 + 2 lambda (1 - a): undamped, the
// family's tail is lambda + l_e, the equilibrium length added to the edge's (design.md 2.3.8). The
// edge term is damped by a / (a + l_e): whole while the uniform core under the edge is thicker than
// the edge, gone when the core has landed (a = 0), so that the landed cloud is the equilibrium
// profile. (Undamped, the mean height is not monotone in a near a = 0 and the inversion below has
// two roots; with the damping it is strictly increasing: checked in 50-digit arithmetic at 14
// heights a for lambda from 1e-10 to 1e5, and on a grid of 2e4 heights in double precision for
// lambda from 1e-12 to 1e4, where above lambda ~ 4e3 rounding (the cancellation below) makes it
// wobble by 1e-12.) The family holds three limits exactly: no mixing (lambda = 0), a top-hat of
// height a = 2 zeta that falls at w_s (ballistic settling); a fresh, well-mixed slurry, a = 1,
// uniform over the gap; the equilibrium, a = 0 and l = lambda, the exponential profile of constant
// diffusivity.
// A cloud lower than the equilibrium (grains just entrained from the bank) is a pure exponential
// with a shorter length l' < lambda.
// Smoothness: c_b / c_mean is C1 in zeta at 1/2 (slope -2 on both sides) but only C0 at the
// equilibrium zeta0 (the branch junction: the slopes differ by 3x to 30x); c_top / c_mean has an
// infinite slope as zeta -> 1/2 from below (the top's diffusive layer, as in the exact solution).
// Limits: constant diffusivity over the gap (the depth mean of the eddy diffusivity); the shape
// of the tail of a transient cloud is approximate (tests/test_suspension.cpp measures it against a
// resolved solve at Pe = 2, 6, 20, 100 and infinity). The closed forms cancel badly for lambda >> 1 (at
// 1e12 the equilibrium's mean height is 0.49988, not 1/2); the ROM's lambda stays below ~0.1 u* / w_s.
namespace propdune::closures {

struct CloudProfile {
  double bed_ratio;      // c at the bank over the mean c (c_b / c_mean)
  double top_ratio;      // c at the slot top (or the top of the gap) over the mean
  double uniform_height; // a, gap units
  double tail_length;    // l, gap units
};

/// The profile of a cloud of mean height zeta (gap units, floored at 1e-4) at the inverse Peclet
/// number lambda = eps / (w_s G) >= 0 (0: no mixing). Above 1/2 (a cloud put in high), the bank ratio
/// continues linearly, C1, to 0 at zeta = 1: 2 - 2 zeta (and the top ratio 2 zeta).
/// uniform_height_guess: where the inversion for a starts (the a of a nearby cloud, e.g. the same
/// one at a slightly different lambda); negative: the ballistic guess 2 zeta - 2 lambda. The root is
/// the same to the inversion's tolerance (a Newton step below 1e-14), which bounds a itself less
/// tightly where the mean height hardly moves with a: near zeta = 1/2 a spreads by up to 3e-12 (lambda
/// <= 3), and above lambda ~ 100 by up to 2e-4; the bank ratio agrees to 1e-15 for lambda <= 1.
CloudProfile cloud_profile(double mean_height, double inverse_peclet, double uniform_height_guess = -1.0);

/// c_b / c_mean of the equilibrium (exponential) profile over the gap: 1 / (lambda (1 - e^(-1/lambda)));
/// infinite at lambda = 0 (no mixing: no suspension is held).
double exponential_bed_ratio(double inverse_peclet);

/// The mean height (gap units) of the equilibrium profile: lambda - e^(-1/lambda) / (1 - e^(-1/lambda)).
double exponential_mean_height(double inverse_peclet);

} // namespace propdune::closures
