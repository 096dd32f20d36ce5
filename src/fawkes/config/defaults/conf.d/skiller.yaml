# The behaviour engine (SPEC §19): plugins skiller and speech. See docs/skiller.md.
#
# Interfaces (type::id, writer):
#   SkillerInterface::Skiller         skiller     skill string, status, error, msgid, controller
#   SkillCatalogInterface::Skiller    skiller     the skills (JSON) and the live state (JSON)
#   SpeechSynthInterface::Speech      speech      what the robot says (the say skill)

skiller:
  # Directories with skill files (*.py, each skill a fawkes.skiller.Skill subclass); skills
  # of the package and of the fawkes.skills entry points are always there
  paths: []

  # Seconds between checks for changed skill files (reloaded without restarting), 0 = never
  reload_interval: 1.0

speech:
  # Time the demo speech synthesis takes per character, and at least per text; seconds
  seconds_per_char: 0.06
  min_duration: 0.5
