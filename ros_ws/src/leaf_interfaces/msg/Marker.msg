# One tracked marker in one camera frame.

string name          # e.g. natural_tip, natural_center, natural_base, artificial_tip ...
float64 x_px         # image column of the marker centre, sub-pixel [px]
float64 y_px         # image row of the marker centre, sub-pixel [px]
float64 x_mm         # calibrated position along the world x axis [mm] (NaN without calibration)
float64 y_mm         # calibrated position along the world y axis (up) [mm] (NaN without calibration)
float32 quality      # 0 (lost) .. 1 (clean match) [-]
bool valid           # false when occluded or lost; the coordinates are then the prediction
