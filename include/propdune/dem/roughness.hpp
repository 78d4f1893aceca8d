#pragma once
// Rough fracture walls from Barton's joint roughness coefficient (JRC).
//
// The seed (section 3.3, Fig. 14) builds its rough slot from Barton's JRC = 10 profile. Here a
// rough wall is a height field h(s): a random self-affine profile sampled at spacing ds along the
// wall (s in [0, L], m), which the caller extrudes along the other in-plane axis. Its amplitude
// is set so that the profile has the JRC asked for, through the profile's Z2.
//
// Method
// 1. Spectral synthesis (Fourier filtering). REF: Saupe D. (1988), "Algorithms for random
//    fractals", in Peitgen & Saupe (eds), The Science of Fractal Images, Springer, ch. 2.
//    A self-affine profile with Hurst exponent H has the power spectrum P(q) ~ q^-(1+2H).
//    Mode 1 <= k < M/2 (wavelength L/k) gets the amplitude k^-(1/2+H) and a phase drawn
//    uniformly in [0, 2 pi) from std::mt19937_64(seed); the mean (k = 0) and the Nyquist mode
//    are zero. An inverse real FFT (GSL gsl_fft_halfcomplex_backward, O(M log M)) gives M samples.
//    The profile is periodic, h(L) = h(0), so its spectrum is exactly the synthesised one and a
//    wall can be tiled; wavelengths longer than L are absent. Phases use the raw generator output
//    (53 bits to [0, 1)), not std::uniform_real_distribution, whose algorithm the standard leaves
//    to each library: the same seed gives the same profile with every compiler.
//    Optional roll-off: with rolloff_length > 0, wavelengths longer than it get the amplitude of
//    that wavelength (a flat spectrum below the roll-off wavenumber, as in Persson et al. 2005,
//    J. Phys.: Condens. Matter 17, R1), so the rms height stops growing with L (see Numbers).
// 2. Hurst exponent, default 0.8. REF: Schmittbuhl J., Gentier S., Roux S. (1993), Field
//    measurements of the roughness of fault surfaces, Geophys. Res. Lett. 20(8), 639-641
//    (H = 0.85 on fault surfaces); Bouchaud E. (1997), Scaling properties of cracks, J. Phys.:
//    Condens. Matter 9, 4319-4344 (H ~ 0.8 for fracture surfaces of many materials).
// 3. Z2, the rms of the profile's first derivative. REF: Myers N.O. (1962), Characterization of
//    surface roughness, Wear 5(3), 182-189:
//        Z2 = sqrt( 1/(n dx^2) sum_{i=0}^{n-1} (y_{i+1} - y_i)^2 ) over n intervals dx.
// 4. JRC from Z2. REF: Tse R., Cruden D.M. (1979), Estimating joint roughness coefficients,
//    Int. J. Rock Mech. Min. Sci. & Geomech. Abstr. 16(5), 303-307, fitted on Barton & Choubey's
//    (1977, Rock Mech. 10, 1-54) ten standard 100 mm profiles (JRC 0-20):
//        JRC = 32.2 + 32.47 log10(Z2)   (Z2 = 0.1019 at JRC 0, 0.2072 at JRC 10, 0.4210 at JRC 20).
//    Z2 depends on the sampling interval (finer sampling sees steeper slopes: Yu X., Vayssade B.
//    (1991), Int. J. Rock Mech. Min. Sci. 28(4), 333-336). Tse & Cruden digitised the profiles at
//    0.05 in = 1.27 mm, so the correlation holds for Z2 at 1.27 mm only. The generated profile is
//    therefore resampled at 1.27 mm (linear interpolation, points s = j x 1.27 mm) and its height
//    scaled so that this Z2 equals z2_from_jrc(jrc) (Z2 is proportional to the amplitude). At
//    its own spacing ds < 1.27 mm the profile's Z2 is larger; the DEM sees those slopes.
//
// Numbers (what the generator derives; H = 0.8, ds = 0.5 mm, JRC 10, seeds 1-5). Over
// L = 100 mm (Barton's profile length): rms height 1.34-1.39 mm, peak to valley 4.8-5.8 mm,
// Z2 0.255-0.264 at 0.5 mm (0.2072 at 1.27 mm by construction). Over the seed's 0.25 m slot the
// rms height grows as L^H to 2.70-2.76 mm (peak to valley 9.7-11.8 mm, more than the seed's
// 6 mm aperture: place the two walls accordingly); with rolloff_length = 0.1 m it stays at
// 1.42-1.45 mm (peak to valley 5.6-7.5 mm). RoughProfile::rms_height(), z2() and jrc() give them
// for any profile.
//
// Units: SI (m). Heights have zero mean over the length (mean_height() = 0 up to rounding).
#include <cstdint>
#include <vector>

namespace propdune::dem {

/// Tse & Cruden's (1979) digitising interval, 0.05 in, m: the interval their JRC(Z2) holds for.
inline constexpr double tse_cruden_interval = 1.27e-3;

/// JRC from Z2 at 1.27 mm (Tse & Cruden 1979), the correlation as fitted (no clamping: it was
/// fitted for JRC 0..20, Z2 0.10..0.42). z2 > 0, else InputError.
double jrc_from_z2(double z2);
/// Z2 at 1.27 mm for a JRC in [0, 20] (inverse of jrc_from_z2), else InputError.
double z2_from_jrc(double jrc);
/// Z2 (Myers 1962) of samples `height` at spacing `ds` (m): at least 2 samples, ds > 0.
double z2_of(const std::vector<double>& height, double ds);

/// A height field h(s) sampled at s_i = i * spacing, i = 0 .. n-1, linear between samples.
struct RoughProfile {
  double spacing = 0.0;       // m, > 0
  std::vector<double> height; // m, at least 2 samples

  /// (n - 1) * spacing, m.
  double length() const;
  /// h(s) by linear interpolation; s in [0, length()], else std::out_of_range.
  double height_at(double s) const;
  /// dh/ds of the segment holding s (the right-hand one at a sample, the last at s = length()).
  double slope_at(double s) const;
  /// Mean and rms height of the piecewise-linear profile (trapezoid rule over the samples), m.
  double mean_height() const;
  double rms_height() const;
  /// Z2 at the profile's own spacing.
  double z2() const;
  /// Z2 of the profile resampled at `interval` (points s = j * interval up to length()).
  double z2_at(double interval) const;
  /// Barton JRC from Z2 at Tse & Cruden's 1.27 mm (jrc_from_z2(z2_at(tse_cruden_interval))).
  double jrc() const;
  /// The profile resampled at s = j * interval, j = 0 .. floor(length() / interval).
  RoughProfile resampled(double interval) const;
};

/// Inputs of a rough wall profile, with their bounds (checked by rough_profile()).
struct RoughProfileSpec {
  double jrc = 10.0;          // Barton JRC, [0, 20]; the seed's Fig. 14 uses 10
  double length = 0.25;       // m, profile length, >= 8 x 1.27 mm; default: the seed's slot (Table 7)
  double spacing = 0.5e-3;    // m, requested sample spacing, 0 < ds < length / 8 (and >= length / 2^24)
  double hurst = 0.8;         // Hurst exponent, 0 < H < 1 (exclusive)
  double rolloff_length = 0;  // m, 0: none (self-affine up to L); else >= 8 x spacing
  std::uint64_t seed = 1;     // std::mt19937_64 seed of the phases
};

/// A random self-affine profile with the spec's JRC (see the file header). The number of
/// intervals M is the smallest 2^a 3^b 5^c >= length / spacing (a fast FFT size), so the actual
/// spacing is length / M <= spec.spacing; the profile spans exactly [0, length] with M + 1
/// samples and h(length) = h(0). Bad inputs: InputError naming the parameter, value and range.
RoughProfile rough_profile(const RoughProfileSpec& spec);

} // namespace propdune::dem
