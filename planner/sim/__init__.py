"""The vehicle as flown: airframe, tracker, release trigger and law, the payload's fall."""
