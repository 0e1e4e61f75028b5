//! twinlab facade
