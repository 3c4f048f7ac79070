#version 3.7;
global_settings { assumed_gamma 1.0 max_trace_level 16 adc_bailout 0.01 }
camera { perspective location <0.001023194,1.100000000,-0.005594729> right <1.000000000,0.000000000,-0.000000000> up <0.000000000,0.000000000,1.000000000> direction <0.000000000,-4.930116168,0.000000000> }
// the room: sky through a window, walls, ceiling light
sky_sphere { pigment { gradient y color_map { [0 rgb <0.55,0.56,0.60>] [0.5 rgb <0.80,0.86,0.95>] [1 rgb <0.60,0.75,1.0>] } } }
light_source { <-0.5, 1.6, 0.4> rgb <1.0,0.98,0.95>*1.1 }
light_source { <0.9, 0.8, -0.9> rgb <0.85,0.9,1.0>*0.45 shadowless }
plane { z, 1.4 pigment { rgb <0.72,0.76,0.80> } finish { diffuse 0.8 } }
box { <-0.55,-0.10,1.39>, <-0.15,0.45,1.395> pigment { rgb <0.25,0.45,0.75> } }
box { <0.25,-0.05,1.39>, <0.70,0.35,1.395> pigment { rgb <0.35,0.62,0.40> } }
box { <-2,0.9,1.38>, <2,1.1,1.39> pigment { rgb <0.9,0.85,0.45> } }
plane { x, -1.6 pigment { rgb <0.80,0.84,0.78> } }
plane { x, 1.8 pigment { rgb <0.78,0.78,0.84> } }
plane { y, 2.2 pigment { rgb 0.9 } }
box { <-1.0,0.5,-2.5>, <0.2,1.6,-2.45> pigment { rgb 1 } finish { emission 1.4 diffuse 0 } }  // window behind the camera
plane { y, -1.2 pigment { checker rgb <0.45,0.45,0.48> rgb <0.55,0.55,0.58> scale 0.3 } }
#declare M_Glass = material { texture { pigment { rgbf <0.97,0.995,0.985,0.985> }
    finish { ambient 0 diffuse 0 specular 0.7 roughness 0.001 reflection { 0.0, 1.0 fresnel on } conserve_energy } }
    interior { ior 1.5 } }
#declare M_Water = material { texture { pigment { rgbf <1,1,1,1> }
    finish { ambient 0 diffuse 0 specular 0.5 roughness 0.002 reflection { 0.0, 1.0 fresnel on } conserve_energy } }
    interior { ior 1.333 } }
#declare T_Berry = texture {
    pigment { bozo turbulence 0.7 color_map { [0.0 rgb <0.50,0.025,0.05>] [0.55 rgb <0.42,0.02,0.045>]
                                            [0.70 rgb <0.24,0.01,0.025>] [1.0 rgb <0.16,0.005,0.02>] } scale 0.0022 }
    finish { ambient 0.02 diffuse 0.75 phong 0.6 phong_size 70 specular 0.25 roughness 0.01 reflection 0.025 } }
box { <-0.6,-0.05,-0.6>, <0.6,0.0,0.6> material { M_Water } }
box { <-0.7,-0.07,-0.7>, <0.7,-0.05,0.7> pigment { rgb <0.20,0.26,0.30> } finish { diffuse 0.8 } }
box { <-0.5,1.9,-0.3>, <0.3,1.95,0.5> pigment { rgb 1 } finish { emission 1.2 diffuse 0 } }
torus { 0.08500, 0.00700 pigment { rgb <0.93,0.86,0.35> } finish { diffuse 0.8 phong 0.4 phong_size 40 } }
#declare BX0 = array[5] { -0.0117456, -0.0108135, -0.0105188, -0.0104629, -0.0103972 };
#declare BZ0 = array[5] { -0.0479657, -0.0482752, -0.0490639, -0.0499639, -0.0492073 };
sphere { 0, 1 texture { T_Berry rotate <216.7255966,349.1064701,270.2150862> } scale <0.0064558,0.0061484,0.0061484> rotate y*9.386 translate <BX0[frame_number], 0.0009949, BZ0[frame_number]> }
#declare BX1 = array[5] { 0.0561766, 0.0562345, 0.0555882, 0.0557914, 0.0556964 };
#declare BZ1 = array[5] { 0.0310958, 0.0309151, 0.0305467, 0.0297109, 0.0302317 };
sphere { 0, 1 texture { T_Berry rotate <337.9601296,229.1637584,226.6716318> } scale <0.0064558,0.0061484,0.0061484> rotate y*87.063 translate <BX1[frame_number], 0.0009949, BZ1[frame_number]> }
#declare BX2 = array[5] { 0.0329296, 0.0329614, 0.0330199, 0.0325562, 0.0322238 };
#declare BZ2 = array[5] { -0.0102641, -0.0107821, -0.0107058, -0.0107933, -0.0108739 };
sphere { 0, 1 texture { T_Berry rotate <302.9423250,206.5161023,288.8387599> } scale <0.0064558,0.0061484,0.0061484> rotate y*107.107 translate <BX2[frame_number], 0.0009949, BZ2[frame_number]> }
#declare BX3 = array[5] { 0.0595188, 0.0601887, 0.0601521, 0.0600839, 0.0601124 };
#declare BZ3 = array[5] { -0.0278981, -0.0288395, -0.0295110, -0.0294200, -0.0288390 };
sphere { 0, 1 texture { T_Berry rotate <41.5277626,94.4055270,347.7133278> } scale <0.0064558,0.0061484,0.0061484> rotate y*18.002 translate <BX3[frame_number], 0.0009949, BZ3[frame_number]> }
#declare BX4 = array[5] { -0.0540777, -0.0533666, -0.0540433, -0.0546520, -0.0541423 };
#declare BZ4 = array[5] { -0.0258420, -0.0256176, -0.0263777, -0.0266746, -0.0268194 };
sphere { 0, 1 texture { T_Berry rotate <108.7112395,203.4562227,112.7960734> } scale <0.0064558,0.0061484,0.0061484> rotate y*99.939 translate <BX4[frame_number], 0.0009949, BZ4[frame_number]> }
#declare BX5 = array[5] { -0.0359127, -0.0352213, -0.0339591, -0.0345822, -0.0349545 };
#declare BZ5 = array[5] { -0.0462394, -0.0448858, -0.0449652, -0.0445462, -0.0444750 };
sphere { 0, 1 texture { T_Berry rotate <81.8895642,87.2499054,43.0059401> } scale <0.0064558,0.0061484,0.0061484> rotate y*14.382 translate <BX5[frame_number], 0.0009949, BZ5[frame_number]> }
#declare BX6 = array[5] { 0.0265178, 0.0272231, 0.0265804, 0.0259527, 0.0264690 };
#declare BZ6 = array[5] { -0.0456436, -0.0450470, -0.0449839, -0.0449000, -0.0439063 };
sphere { 0, 1 texture { T_Berry rotate <125.1027362,98.8923705,347.0941828> } scale <0.0064558,0.0061484,0.0061484> rotate y*156.447 translate <BX6[frame_number], 0.0009949, BZ6[frame_number]> }
#declare BX7 = array[5] { -0.0098234, -0.0104233, -0.0105496, -0.0102948, -0.0104616 };
#declare BZ7 = array[5] { 0.0031985, 0.0026422, 0.0028622, 0.0027157, 0.0023332 };
sphere { 0, 1 texture { T_Berry rotate <276.3086083,100.6218388,276.0005402> } scale <0.0064558,0.0061484,0.0061484> rotate y*109.767 translate <BX7[frame_number], 0.0009949, BZ7[frame_number]> }
#declare BX8 = array[5] { -0.0385468, -0.0400823, -0.0402469, -0.0403152, -0.0398323 };
#declare BZ8 = array[5] { -0.0002410, -0.0005856, -0.0001634, 0.0003404, 0.0005362 };
sphere { 0, 1 texture { T_Berry rotate <21.9350478,37.4724346,53.0910632> } scale <0.0064558,0.0061484,0.0061484> rotate y*5.496 translate <BX8[frame_number], 0.0009949, BZ8[frame_number]> }
#declare BX9 = array[5] { -0.0050346, -0.0051854, -0.0055587, -0.0056686, -0.0055074 };
#declare BZ9 = array[5] { 0.0689887, 0.0680471, 0.0677859, 0.0679973, 0.0682082 };
sphere { 0, 1 texture { T_Berry rotate <251.1323440,267.9399849,243.6732861> } scale <0.0064558,0.0061484,0.0061484> rotate y*77.057 translate <BX9[frame_number], 0.0009949, BZ9[frame_number]> }
#declare BX10 = array[5] { 0.0372000, 0.0374084, 0.0377591, 0.0380400, 0.0375163 };
#declare BZ10 = array[5] { -0.0347052, -0.0360979, -0.0356260, -0.0357143, -0.0359754 };
sphere { 0, 1 texture { T_Berry rotate <64.6826724,69.4847478,113.7063244> } scale <0.0064558,0.0061484,0.0061484> rotate y*174.015 translate <BX10[frame_number], 0.0009949, BZ10[frame_number]> }
#declare BX11 = array[5] { 0.0103919, 0.0111983, 0.0119954, 0.0114700, 0.0111390 };
#declare BZ11 = array[5] { -0.0581625, -0.0581396, -0.0575233, -0.0566899, -0.0574398 };
sphere { 0, 1 texture { T_Berry rotate <91.5765346,75.9976066,118.2743640> } scale <0.0064558,0.0061484,0.0061484> rotate y*167.194 translate <BX11[frame_number], 0.0009949, BZ11[frame_number]> }
#declare BX12 = array[5] { 0.0137619, 0.0150654, 0.0147184, 0.0154427, 0.0154846 };
#declare BZ12 = array[5] { 0.0435589, 0.0437608, 0.0439010, 0.0446627, 0.0449996 };
sphere { 0, 1 texture { T_Berry rotate <53.0196443,260.1207182,255.0413726> } scale <0.0064558,0.0061484,0.0061484> rotate y*120.203 translate <BX12[frame_number], 0.0009949, BZ12[frame_number]> }
#declare BX13 = array[5] { 0.0281826, 0.0281869, 0.0279677, 0.0290206, 0.0286635 };
#declare BZ13 = array[5] { 0.0431373, 0.0417310, 0.0426320, 0.0422255, 0.0420244 };
sphere { 0, 1 texture { T_Berry rotate <292.1440942,187.9255767,119.2374839> } scale <0.0064558,0.0061484,0.0061484> rotate y*105.705 translate <BX13[frame_number], 0.0009949, BZ13[frame_number]> }
#declare BX14 = array[5] { -0.0510937, -0.0503482, -0.0513427, -0.0511251, -0.0502027 };
#declare BZ14 = array[5] { -0.0121537, -0.0128895, -0.0116679, -0.0118927, -0.0117239 };
sphere { 0, 1 texture { T_Berry rotate <35.8166826,67.0765475,265.5512385> } scale <0.0064558,0.0061484,0.0061484> rotate y*71.182 translate <BX14[frame_number], 0.0009949, BZ14[frame_number]> }
#declare BX15 = array[5] { -0.0376434, -0.0383341, -0.0371809, -0.0370193, -0.0372846 };
#declare BZ15 = array[5] { -0.0303642, -0.0295976, -0.0300265, -0.0305537, -0.0303508 };
sphere { 0, 1 texture { T_Berry rotate <167.2836167,116.6947965,326.3095073> } scale <0.0064558,0.0061484,0.0061484> rotate y*120.914 translate <BX15[frame_number], 0.0009949, BZ15[frame_number]> }
#declare BX16 = array[5] { 0.0197987, 0.0192269, 0.0195341, 0.0194973, 0.0193443 };
#declare BZ16 = array[5] { -0.0271025, -0.0265745, -0.0259497, -0.0252624, -0.0251846 };
sphere { 0, 1 texture { T_Berry rotate <112.9720981,288.1165246,122.0073131> } scale <0.0064558,0.0061484,0.0061484> rotate y*129.952 translate <BX16[frame_number], 0.0009949, BZ16[frame_number]> }
#declare BX17 = array[5] { 0.0671581, 0.0661652, 0.0661652, 0.0665254, 0.0653005 };
#declare BZ17 = array[5] { 0.0007901, 0.0020640, 0.0020640, 0.0023724, 0.0024246 };
sphere { 0, 1 texture { T_Berry rotate <207.6858804,331.0799396,278.3827871> } scale <0.0064558,0.0061484,0.0061484> rotate y*69.819 translate <BX17[frame_number], 0.0009949, BZ17[frame_number]> }
#declare BX18 = array[5] { -0.0173884, -0.0177334, -0.0185591, -0.0178876, -0.0173934 };
#declare BZ18 = array[5] { -0.0238677, -0.0234915, -0.0225783, -0.0226350, -0.0232536 };
sphere { 0, 1 texture { T_Berry rotate <15.9205222,168.1419466,130.0165006> } scale <0.0064558,0.0061484,0.0061484> rotate y*11.978 translate <BX18[frame_number], 0.0009949, BZ18[frame_number]> }
#declare BX19 = array[5] { -0.0287381, -0.0288502, -0.0296095, -0.0294902, -0.0301682 };
#declare BZ19 = array[5] { 0.0285547, 0.0282321, 0.0288927, 0.0280564, 0.0263423 };
sphere { 0, 1 texture { T_Berry rotate <216.1071842,60.3232831,31.6017821> } scale <0.0064558,0.0061484,0.0061484> rotate y*16.441 translate <BX19[frame_number], 0.0009949, BZ19[frame_number]> }
#declare BX20 = array[5] { 0.0027163, 0.0033948, 0.0043840, 0.0057147, 0.0071637 };
#declare BZ20 = array[5] { 0.0574786, 0.0575027, 0.0574052, 0.0559507, 0.0558589 };
sphere { 0, 1 texture { T_Berry rotate <153.7040575,179.3591271,175.6193570> } scale <0.0064558,0.0061484,0.0061484> rotate y*30.883 translate <BX20[frame_number], 0.0009949, BZ20[frame_number]> }
#declare BX21 = array[5] { -0.0161077, -0.0172223, -0.0180066, -0.0183271, -0.0183530 };
#declare BZ21 = array[5] { -0.0639058, -0.0636802, -0.0636792, -0.0634970, -0.0628481 };
sphere { 0, 1 texture { T_Berry rotate <307.3169554,285.0516748,97.6262398> } scale <0.0064558,0.0061484,0.0061484> rotate y*106.642 translate <BX21[frame_number], 0.0009949, BZ21[frame_number]> }
#declare BX22 = array[5] { -0.0319958, -0.0323052, -0.0322134, -0.0314918, -0.0308919 };
#declare BZ22 = array[5] { -0.0605594, -0.0608832, -0.0603485, -0.0601986, -0.0592615 };
sphere { 0, 1 texture { T_Berry rotate <260.5308587,137.0439762,228.0977683> } scale <0.0064558,0.0061484,0.0061484> rotate y*105.207 translate <BX22[frame_number], 0.0009949, BZ22[frame_number]> }
#declare BX23 = array[5] { 0.0211805, 0.0208673, 0.0218507, 0.0224914, 0.0219707 };
#declare BZ23 = array[5] { 0.0034042, 0.0043489, 0.0042271, 0.0046122, 0.0050246 };
sphere { 0, 1 texture { T_Berry rotate <162.6617733,108.5268740,76.5901241> } scale <0.0064558,0.0061484,0.0061484> rotate y*92.507 translate <BX23[frame_number], 0.0009949, BZ23[frame_number]> }
#declare BX24 = array[5] { 0.0055804, 0.0052451, 0.0053826, 0.0050063, 0.0038175 };
#declare BZ24 = array[5] { -0.0040635, -0.0042020, -0.0028709, -0.0025159, -0.0036199 };
sphere { 0, 1 texture { T_Berry rotate <82.0195552,100.3427719,49.3853445> } scale <0.0064558,0.0061484,0.0061484> rotate y*144.644 translate <BX24[frame_number], 0.0009949, BZ24[frame_number]> }
#declare BX25 = array[5] { 0.0140216, 0.0145693, 0.0144574, 0.0143136, 0.0142160 };
#declare BZ25 = array[5] { 0.0187177, 0.0195643, 0.0189766, 0.0182855, 0.0182667 };
sphere { 0, 1 texture { T_Berry rotate <315.1450793,275.6213451,169.6046929> } scale <0.0064558,0.0061484,0.0061484> rotate y*25.104 translate <BX25[frame_number], 0.0009949, BZ25[frame_number]> }
#declare BX26 = array[5] { 0.0666515, 0.0664675, 0.0664675, 0.0657004, 0.0657280 };
#declare BZ26 = array[5] { 0.0160983, 0.0154127, 0.0154127, 0.0160176, 0.0168288 };
sphere { 0, 1 texture { T_Berry rotate <126.4983329,176.5300037,178.0168608> } scale <0.0064558,0.0061484,0.0061484> rotate y*102.141 translate <BX26[frame_number], 0.0009949, BZ26[frame_number]> }
#declare BX27 = array[5] { 0.0447829, 0.0459158, 0.0441858, 0.0434484, 0.0428107 };
#declare BZ27 = array[5] { 0.0013965, 0.0014398, 0.0013663, 0.0018269, 0.0013941 };
sphere { 0, 1 texture { T_Berry rotate <22.5011345,251.2376945,27.8048119> } scale <0.0064558,0.0061484,0.0061484> rotate y*9.681 translate <BX27[frame_number], 0.0009949, BZ27[frame_number]> }
#declare BX28 = array[5] { 0.0223249, 0.0228635, 0.0231501, 0.0219629, 0.0220433 };
#declare BZ28 = array[5] { 0.0610019, 0.0602244, 0.0601893, 0.0599242, 0.0598650 };
sphere { 0, 1 texture { T_Berry rotate <188.7956094,313.0269747,54.2586863> } scale <0.0064558,0.0061484,0.0061484> rotate y*45.784 translate <BX28[frame_number], 0.0009949, BZ28[frame_number]> }
#declare BX29 = array[5] { -0.0663302, -0.0656478, -0.0657066, -0.0660936, -0.0658079 };
#declare BZ29 = array[5] { -0.0140522, -0.0150243, -0.0155794, -0.0152278, -0.0147739 };
sphere { 0, 1 texture { T_Berry rotate <85.6390094,120.7567801,198.0464802> } scale <0.0064558,0.0061484,0.0061484> rotate y*50.034 translate <BX29[frame_number], 0.0009949, BZ29[frame_number]> }
#declare BX30 = array[5] { 0.0292539, 0.0287893, 0.0303752, 0.0310684, 0.0322776 };
#declare BZ30 = array[5] { -0.0603744, -0.0606326, -0.0602574, -0.0601134, -0.0601459 };
sphere { 0, 1 texture { T_Berry rotate <33.3203255,112.6622847,339.0989176> } scale <0.0064558,0.0061484,0.0061484> rotate y*102.669 translate <BX30[frame_number], 0.0009949, BZ30[frame_number]> }
#declare BX31 = array[5] { 0.0430329, 0.0431927, 0.0422160, 0.0409995, 0.0403501 };
#declare BZ31 = array[5] { -0.0491589, -0.0488663, -0.0486599, -0.0486120, -0.0491443 };
sphere { 0, 1 texture { T_Berry rotate <15.9133020,166.1947102,12.0588611> } scale <0.0064558,0.0061484,0.0061484> rotate y*80.295 translate <BX31[frame_number], 0.0009949, BZ31[frame_number]> }
