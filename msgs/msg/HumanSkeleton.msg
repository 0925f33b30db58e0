# One person as a tracker sees them, mapped onto the canonical joints and limbs.
uint8 TRACKING_OFF=0           # not tracked: the person's joints are not to be trusted
uint8 TRACKING_OK=1
uint8 TRACKING_SEARCHING=2     # the tracker lost the person and is looking for them

string id                      # the tracker's id of the person
string source                  # the adapter: native, azure_kinect, zed, ros4hri
uint8 tracking_state
float64 confidence             # 0 … 1 (1 when the tracker gives none)
HumanJoint[] joints
HumanLimb[] limbs
