#pragma once
// Foot contact from a normal force (or a contact flag) with hysteresis: a Schmitt trigger whose make and
// break thresholds differ, and whose switch needs the condition to hold for a minimum time, so that force
// noise around one threshold does not make the contact chatter.
namespace legslam {

struct ContactDetectorConfig {
  double make_force = 40.0;    ///< N, a foot in swing enters stance once the force stays >= this ...
  double break_force = 20.0;   ///< N, ... and a foot in stance leaves it once the force stays <= this
  double make_time = 0.01;     ///< s, how long the make condition must hold
  double break_time = 0.01;    ///< s, how long the break condition must hold
};

class ContactDetector {
 public:
  /// Throws legslam::Error when break_force > make_force or a time is negative.
  explicit ContactDetector(const ContactDetectorConfig& config = {});

  /// Feeds one force sample at time t (non-decreasing); returns the contact state after it.
  bool update(double t, double force);
  /// Feeds a contact flag (already decided elsewhere) through the same minimum-time filter.
  bool updateFlag(double t, bool contact);
  bool inContact() const { return contact_; }
  /// Time of the last switch (into or out of contact), -inf before the first.
  double lastSwitch() const { return last_switch_; }
  const ContactDetectorConfig& config() const { return config_; }

 private:
  bool apply(double t, bool want_make, bool want_break);
  ContactDetectorConfig config_;
  bool contact_ = false;
  double pending_since_;  ///< start of the current run of samples asking for a switch (NaN: none)
  double last_switch_;
};

}  // namespace legslam
